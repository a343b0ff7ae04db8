#include "cemrrl/nn/squashed_gaussian.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "grad_check.h"

namespace cemrrl::nn {
namespace {

using testing::MatD;
using RowD = RowVector<double>;

// Trunk [2A, B] with log sigma in range, plus fixed noise.
void MakeInputs(int a, int b, uint64_t seed, MatD* trunk, MatD* eps) {
  Rng rng(seed);
  *trunk = testing::RandomMatrix(&rng, 2 * a, b, 0.7);
  *eps = testing::RandomMatrix(&rng, a, b);
}

TEST(SquashedGaussianTest, LogProbMatchesNaiveFormula) {
  MatD trunk, eps;
  MakeInputs(2, 6, 1, &trunk, &eps);
  SquashedGaussianCache<double> c;
  SquashedGaussianSample(trunk, eps, &c);
  for (int j = 0; j < 6; ++j) {
    double naive = 0;
    for (int i = 0; i < 2; ++i) {
      const double mu = trunk(i, j), ls = trunk(2 + i, j), sd = std::exp(ls);
      const double u = mu + sd * eps(i, j);
      EXPECT_NEAR(c.action(i, j), std::tanh(u), 1e-14);
      // log N(u; mu, sd) - log(1 - tanh^2 u), without the 1e-6 fudge.
      naive += -0.5 * std::pow((u - mu) / sd, 2) - ls - 0.5 * std::log(2 * std::numbers::pi) -
               std::log(1 - std::tanh(u) * std::tanh(u));
    }
    EXPECT_NEAR(c.log_prob(j), naive, 1e-9);
  }
}

TEST(SquashedGaussianTest, SamplePathGradientMatchesFiniteDifferences) {
  MatD trunk, eps;
  MakeInputs(3, 4, 2, &trunk, &eps);
  Rng rng(3);
  const MatD ra = testing::RandomMatrix(&rng, 3, 4);   // L = sum(ra .* a) + sum(rl .* logp)
  const MatD rl = testing::RandomMatrix(&rng, 1, 4);
  auto loss = [&]() {
    SquashedGaussianCache<double> c;
    SquashedGaussianSample(trunk, eps, &c);
    return (c.action.array() * ra.array()).sum() + (c.log_prob.array() * rl.row(0).array()).sum();
  };
  SquashedGaussianCache<double> c;
  SquashedGaussianSample(trunk, eps, &c);
  MatD d_trunk;
  SquashedGaussianBackward(c, ra, RowD(rl.row(0)), &d_trunk);
  const Eigen::VectorXd num = testing::NumericGrad(loss, trunk.data(), trunk.size());
  EXPECT_LT(testing::MaxRelError(testing::Flat(d_trunk), num), testing::kGradTol);
  // Each path alone (empty = zero).
  MatD d_only_logp;
  SquashedGaussianBackward(c, MatD(), RowD(rl.row(0)), &d_only_logp);
  MatD d_only_a;
  SquashedGaussianBackward(c, ra, RowD(), &d_only_a);
  EXPECT_LT((d_only_logp + d_only_a - d_trunk).norm(), 1e-12);
}

TEST(SquashedGaussianTest, ClampedLogStdHasZeroGradient) {
  MatD trunk(2, 3), eps(1, 3);
  trunk << 0.1, -0.2, 0.3,  //
      -25.0, 3.5, 0.5;      // below, above, inside [-20, 2]
  eps << 0.4, -1.0, 0.7;
  SquashedGaussianCache<double> c;
  SquashedGaussianSample(trunk, eps, &c);
  EXPECT_DOUBLE_EQ(c.log_std(0, 0), kLogStdMin);
  EXPECT_DOUBLE_EQ(c.log_std(0, 1), kLogStdMax);
  MatD d;
  SquashedGaussianBackward(c, MatD::Ones(1, 3), RowD::Ones(3), &d);
  EXPECT_EQ(d(1, 0), 0.0);
  EXPECT_EQ(d(1, 1), 0.0);
  EXPECT_NE(d(1, 2), 0.0);
  EXPECT_NE(d(0, 0), 0.0);  // mu still gets its gradient
}

TEST(SquashedGaussianTest, LogProbOfGivenUAndItsGradient) {
  MatD trunk, eps;
  MakeInputs(2, 5, 4, &trunk, &eps);
  SquashedGaussianCache<double> c;
  SquashedGaussianSample(trunk, eps, &c);
  RowD lp;
  MatD d;
  SquashedGaussianLogProb(trunk, c.u, &lp, &d);
  EXPECT_LT((lp - c.log_prob).cwiseAbs().maxCoeff(), 1e-10);
  Rng rng(5);
  const RowD w = testing::RandomMatrix(&rng, 1, 5).row(0);
  auto loss = [&]() {
    RowD l;
    SquashedGaussianLogProb<double>(trunk, c.u, &l);
    return (l.array() * w.array()).sum();
  };
  const MatD weighted = d.array().rowwise() * w.array();
  EXPECT_LT(testing::MaxRelError(testing::Flat(weighted),
                                 testing::NumericGrad(loss, trunk.data(), trunk.size())),
            testing::kGradTol);
}

TEST(SquashedGaussianTest, ModeIsTanhMeanAndStableForLargeU) {
  MatD trunk(4, 1);
  trunk << 30.0, -0.3, 0.0, 0.0;
  MatD a;
  SquashedGaussianMode(trunk, &a);
  EXPECT_NEAR(a(0), std::tanh(30.0), 1e-14);
  EXPECT_NEAR(a(1), std::tanh(-0.3), 1e-14);
  // |u| = 30: the naive log(1 - tanh^2 + 1e-6) form would cap the correction; ours is finite
  // and exact (log(1 - tanh^2 u) ~ log 4 - 2|u|).
  SquashedGaussianCache<double> c;
  SquashedGaussianSample(trunk, MatD::Zero(2, 1), &c);
  const double expected = -2 * 0.5 * std::log(2 * std::numbers::pi) -
                          (std::log(4.0) - 60.0) - std::log(1 - std::pow(std::tanh(0.3), 2));
  EXPECT_NEAR(c.log_prob(0), expected, 1e-9);
}

TEST(SquashedGaussianTest, FloatSampleMatchesDouble) {
  MatD trunk, eps;
  MakeInputs(2, 8, 6, &trunk, &eps);
  SquashedGaussianCache<double> cd;
  SquashedGaussianSample(trunk, eps, &cd);
  SquashedGaussianCache<float> cf;
  SquashedGaussianSample(Matrix<float>(trunk.cast<float>()), Matrix<float>(eps.cast<float>()),
                         &cf);
  EXPECT_LT((cf.action.cast<double>() - cd.action).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((cf.log_prob.cast<double>() - cd.log_prob).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(SquashedGaussianTest, StandardNormalNoiseIsSeeded) {
  Rng a(7), b(7);
  MatD e1(2, 500), e2(2, 500);
  FillStandardNormal(&a, &e1);
  FillStandardNormal(&b, &e2);
  EXPECT_EQ(e1, e2);
  EXPECT_NEAR(e1.mean(), 0.0, 0.1);
  EXPECT_NEAR(e1.squaredNorm() / e1.size(), 1.0, 0.15);
}

}  // namespace
}  // namespace cemrrl::nn
