#include "cemrrl/nn/twin_q.h"

#include <gtest/gtest.h>

#include "grad_check.h"

namespace cemrrl::nn {
namespace {

using testing::MatD;
using RowD = RowVector<double>;

TEST(TwinQTest, ConfigIsTrunkWithTwoOutputs) {
  const MlpConfig c = TwinQConfig(3 * 79 + 6);
  EXPECT_EQ(c.sizes, (std::vector<int>{243, 256, 256, 2}));
  EXPECT_EQ(c.activation, Activation::kRelu);
  EXPECT_FALSE(c.layer_norm);
}

TEST(TwinQTest, MinQRoutesGradientToSmallerHead) {
  MatD q(2, 3);
  q << 1.0, 5.0, 2.0,  //
      3.0, 4.0, 2.0;
  RowD m;
  MinQ(q, &m);
  EXPECT_EQ(m, (RowD(3) << 1.0, 4.0, 2.0).finished());
  MatD dq;
  MinQBackward(q, RowD::Constant(3, 7.0), &dq);
  MatD expected(2, 3);
  expected << 7, 0, 7,  //
      0, 7, 0;           // tie -> Q1
  EXPECT_EQ(dq, expected);
}

// Actor-style loss L = sum_b r_b * min(Q1, Q2)(x_b): gradients w.r.t. the critic parameters
// and the critic input (whose last rows are the actions: dQ/da).
TEST(TwinQTest, TrunkGradientsIncludingInputMatchFiniteDifferences) {
  ParamLayout layout;
  Mlp<double> critic(&layout, "critic", TwinQConfig(7, {12, 10}));
  ParamBuffer<double> p(layout);
  Rng rng(1);
  critic.InitDefault(&p, &rng);
  MatD x = testing::RandomMatrix(&rng, 7, 6);
  const RowD r = testing::RandomMatrix(&rng, 1, 6).row(0);
  auto loss = [&]() {
    MlpCache<double> c;
    RowD m;
    MinQ(critic.Forward(p, x, &c), &m);
    return (m.array() * r.array()).sum();
  };
  MlpCache<double> cache;
  const MatD q = critic.Forward(p, x, &cache);
  MatD dq, dx;
  MinQBackward(q, r, &dq);
  critic.Backward(&p, &cache, dq, &dx);
  EXPECT_LT(testing::MaxRelError(p.grads(), testing::NumericGrad(loss, p.values().data(), p.size())),
            testing::kGradTol);
  const Eigen::VectorXd num_x = testing::NumericGrad(loss, x.data(), x.size());
  EXPECT_LT(testing::MaxRelError(testing::Flat(dx), num_x), testing::kGradTol);
  // The actor path needs only dQ/da (bottom 2 rows) and must not touch critic grads.
  p.ZeroGrad();
  MatD dx_only;
  critic.Backward(&p, &cache, dq, &dx_only, GradMode::kInputOnly);
  EXPECT_EQ(p.grads().norm(), 0.0);
  EXPECT_LT((dx_only.bottomRows(2) - dx.bottomRows(2)).norm(), 1e-14);
}

}  // namespace
}  // namespace cemrrl::nn
