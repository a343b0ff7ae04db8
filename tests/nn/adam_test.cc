#include "cemrrl/nn/adam.h"

#include <gtest/gtest.h>

#include <cmath>

#include "cemrrl/nn/linear.h"

namespace cemrrl::nn {

namespace {

// f(theta) = theta^2, theta_0 = 1, lr = 0.1, PyTorch defaults (b1 0.9, b2 0.999, eps 1e-8).
// t=1: g = 2, m = 0.2, v = 0.004; mhat = 0.2/0.1 = 2, vhat = 0.004/0.001 = 4
//      theta = 1 - 0.1 * 2 / (2 + 1e-8)                        = 0.9000000005
// t=2: g = 1.800000001, m = 0.18 + 0.18 = 0.3600000001, v = 0.003996 + 0.00324 = 0.007236
//      mhat = 0.36/0.19 = 1.894737, sqrt(vhat) = sqrt(0.007236/0.001999) = 1.902580
//      theta = 0.9000000005 - 0.1 * 1.894737 / 1.902580        = 0.8004122287
// t=3: g = 1.6008244574, m = 0.4840824458, v = 0.0097914029
//      theta = 0.8004122287 - 0.1 * (m/0.271) / (sqrt(v/0.002997003) + 1e-8) = 0.7015862729
TEST(AdamTest, MatchesHandComputedQuadraticSteps) {
  Adam<double> adam(1);
  Vector<double> theta(1), grad(1);
  theta << 1.0;
  const double expected[] = {0.9000000005, 0.8004122287, 0.7015862729};
  for (int t = 0; t < 3; ++t) {
    grad(0) = 2 * theta(0);
    adam.Step(theta, grad, 0.1);
    EXPECT_NEAR(theta(0), expected[t], 1e-10) << "step " << t + 1;
  }
  EXPECT_EQ(adam.step(), 3);
  EXPECT_NEAR(adam.m()(0), 0.4840824458, 1e-9);
  EXPECT_NEAR(adam.v()(0), 0.0097914029, 1e-9);
}

TEST(AdamTest, LearningRateCanChangeEveryStep) {
  // First step moves by ~lr whatever the gradient scale (mhat/sqrt(vhat) = sign(g)).
  Adam<double> adam(2);
  Vector<double> p = Vector<double>::Zero(2), g(2);
  g << 5.0, -0.01;
  adam.Step(p, g, 0.01);
  EXPECT_NEAR(p(0), -0.01, 1e-9);
  EXPECT_NEAR(p(1), 0.01, 1e-6);
  const Vector<double> before = p;
  adam.Step(p, g, 0.0);  // lr 0: no move, but the state advances
  EXPECT_EQ(p, before);
  EXPECT_EQ(adam.step(), 2);
}

TEST(AdamTest, StateRoundTripsForCheckpoints) {
  Adam<float> a(3), b(3);
  Vector<float> pa = Vector<float>::Ones(3), pb, g(3);
  g << 0.3f, -1.0f, 2.0f;
  a.Step(pa, g, 1e-2);
  pb = pa;
  // Restore a's state into b, then both must take identical steps.
  b.m() = a.m();
  b.v() = a.v();
  b.set_step(a.step());
  a.Step(pa, g, 1e-2);
  b.Step(pb, g, 1e-2);
  EXPECT_EQ(pa, pb);
}

TEST(AdamTest, StepsAParamBufferAndClipsGlobalNorm) {
  ParamLayout layout;
  Linear<double> lin(&layout, "fc", 2, 2);
  ParamBuffer<double> p(layout);
  p.grads().setConstant(3.0);  // 6 entries: norm = 3 sqrt(6)
  Adam<double> adam(p.size(), AdamConfig{.max_grad_norm = 1.0});
  const double norm = adam.Step(&p, 0.1);
  EXPECT_NEAR(norm, 3.0 * std::sqrt(6.0), 1e-12);
  EXPECT_NEAR(p.grads().norm(), 1.0, 1e-5);  // clipped in place
  EXPECT_NEAR(p.values()(0), -0.1, 1e-6);
  // Off by default: grads untouched.
  p.grads().setConstant(3.0);
  Adam<double> plain(p.size());
  plain.Step(&p, 0.1);
  EXPECT_DOUBLE_EQ(p.grads()(0), 3.0);
}

TEST(AdamTest, ClipGradNormLeavesSmallGradients) {
  Vector<double> g(2);
  g << 0.3, 0.4;
  EXPECT_DOUBLE_EQ(ClipGradNorm<double>(1.0, g), 0.5);
  EXPECT_DOUBLE_EQ(g(0), 0.3);
  EXPECT_NEAR(ClipGradNorm<double>(0.25, g), 0.5, 1e-15);
  EXPECT_NEAR(g.norm(), 0.25, 1e-6);
}

}  // namespace
}  // namespace cemrrl::nn
