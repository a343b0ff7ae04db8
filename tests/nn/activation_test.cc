#include "cemrrl/nn/activation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "grad_check.h"

namespace cemrrl::nn {
namespace {

using testing::MatD;

class ActivationGradTest : public ::testing::TestWithParam<Activation> {};

TEST_P(ActivationGradTest, MatchesFiniteDifferences) {
  const Activation act = GetParam();
  Rng rng(1);
  MatD x = testing::RandomMatrix(&rng, 6, 5);
  // Keep away from the ReLU kink where the derivative is undefined.
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (std::abs(x(i)) < 1e-2) x(i) = 0.5;
  }
  const MatD r = testing::RandomMatrix(&rng, 6, 5);
  auto loss = [&]() {
    MatD y;
    ActivationForward(act, x, &y);
    return (y.array() * r.array()).sum();
  };
  MatD y;
  ActivationForward(act, x, &y);
  MatD dx;
  ActivationBackward(act, y, r, &dx);
  const Eigen::VectorXd num = testing::NumericGrad(loss, x.data(), x.size());
  EXPECT_LT(testing::MaxRelError(testing::Flat(dx), num), testing::kGradTol)
      << ActivationName(act);
}

INSTANTIATE_TEST_SUITE_P(All, ActivationGradTest,
                         ::testing::Values(Activation::kIdentity, Activation::kRelu,
                                           Activation::kLeakyRelu, Activation::kTanh));

TEST(ActivationTest, ForwardValues) {
  MatD x(1, 4);
  x << -2.0, -0.5, 0.5, 3.0;
  MatD y;
  ActivationForward(Activation::kRelu, x, &y);
  EXPECT_EQ(y(0), 0.0);
  EXPECT_EQ(y(3), 3.0);
  ActivationForward(Activation::kLeakyRelu, x, &y);
  EXPECT_DOUBLE_EQ(y(0), -0.02);
  EXPECT_DOUBLE_EQ(y(2), 0.5);
  ActivationForward(Activation::kTanh, x, &y);
  EXPECT_DOUBLE_EQ(y(1), std::tanh(-0.5));
  MatD z = x;
  ActivationForwardInPlace(Activation::kLeakyRelu, &z);
  EXPECT_DOUBLE_EQ(z(1), -0.005);
}

}  // namespace
}  // namespace cemrrl::nn
