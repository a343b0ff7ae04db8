#include "cemrrl/nn/loss.h"

#include <gtest/gtest.h>

#include <cmath>

#include "grad_check.h"

namespace cemrrl::nn {
namespace {

using testing::MatD;
using RowD = RowVector<double>;

TEST(LossTest, MseValueAndGradient) {
  MatD pred(2, 2), target(2, 2);
  pred << 1, 2, 3, 4;
  target << 0, 2, 5, 4;
  // ((1)^2 + 0 + (-2)^2 + 0) / 4 = 1.25
  MatD grad;
  EXPECT_DOUBLE_EQ(MseLoss(pred, target, &grad), 1.25);
  Rng rng(1);
  MatD p = testing::RandomMatrix(&rng, 3, 4);
  const MatD t = testing::RandomMatrix(&rng, 3, 4);
  MseLoss(p, t, &grad);
  auto f = [&]() { return MseLoss<double>(p, t, nullptr); };
  EXPECT_LT(testing::MaxRelError(testing::Flat(grad), testing::NumericGrad(f, p.data(), p.size())),
            testing::kGradTol);
}

TEST(LossTest, SquaredErrorSumsFeaturesAveragesBatch) {
  MatD pred(2, 2), target = MatD::Zero(2, 2);
  pred << 1, 0, 2, 3;  // columns (1, 2), (0, 3): ||.||^2 = 5, 9 -> mean 7
  MatD grad;
  EXPECT_DOUBLE_EQ(SquaredErrorLoss(pred, target, &grad), 7.0);
  Rng rng(2);
  MatD p = testing::RandomMatrix(&rng, 3, 5);
  const MatD t = testing::RandomMatrix(&rng, 3, 5);
  SquaredErrorLoss(p, t, &grad);
  auto f = [&]() { return SquaredErrorLoss<double>(p, t, nullptr); };
  EXPECT_LT(testing::MaxRelError(testing::Flat(grad), testing::NumericGrad(f, p.data(), p.size())),
            testing::kGradTol);
}

TEST(LossTest, L2NormLossIsMeanNoveltyWithGradient) {
  MatD pred(2, 2), target = MatD::Zero(2, 2);
  pred << 3, 0, 4, 0;  // norms 5 and 0 -> mean 2.5; zero-norm sample has zero gradient
  MatD grad;
  RowD norms;
  EXPECT_DOUBLE_EQ(L2NormLoss(pred, target, &grad, &norms), 2.5);
  EXPECT_DOUBLE_EQ(norms(0), 5.0);
  EXPECT_DOUBLE_EQ(norms(1), 0.0);
  EXPECT_DOUBLE_EQ(grad(0, 0), 0.3);  // (3/5) / 2
  EXPECT_EQ(grad.col(1).norm(), 0.0);
  Rng rng(3);
  MatD p = testing::RandomMatrix(&rng, 4, 6);
  const MatD t = testing::RandomMatrix(&rng, 4, 6);
  L2NormLoss(p, t, &grad);
  auto f = [&]() { return L2NormLoss<double>(p, t, nullptr); };
  EXPECT_LT(testing::MaxRelError(testing::Flat(grad), testing::NumericGrad(f, p.data(), p.size())),
            testing::kGradTol);
}

TEST(LossTest, TwinQLossSumsHeads) {
  MatD q(2, 2);
  q << 1, 2,  //
      3, 0;
  const RowD y = (RowD(2) << 1, 1).finished();
  // Q1: (0 + 1)/2 = 0.5, Q2: (4 + 1)/2 = 2.5
  MatD grad;
  EXPECT_DOUBLE_EQ(TwinQLoss(q, y, &grad), 3.0);
  Rng rng(4);
  MatD qr = testing::RandomMatrix(&rng, 2, 5);
  const RowD yr = testing::RandomMatrix(&rng, 1, 5).row(0);
  TwinQLoss(qr, yr, &grad);
  auto f = [&]() { return TwinQLoss<double>(qr, yr, nullptr); };
  EXPECT_LT(
      testing::MaxRelError(testing::Flat(grad), testing::NumericGrad(f, qr.data(), qr.size())),
      testing::kGradTol);
}

TEST(LossTest, MeanLoss) {
  const RowD x = (RowD(4) << 1, 2, 3, 6).finished();
  RowD grad;
  EXPECT_DOUBLE_EQ(MeanLoss(x, &grad), 3.0);
  EXPECT_EQ(grad, RowD::Constant(4, 0.25));
}

TEST(LossTest, HuberIsQuadraticInsideLinearOutsideWithGradient) {
  MatD pred(1, 4), target = MatD::Zero(1, 4);
  pred << 0.5, -0.5, 3.0, -2.0;  // delta 1: 0.125, 0.125, 1 * (3 - 0.5), 1 * (2 - 0.5)
  MatD grad;
  EXPECT_DOUBLE_EQ(HuberLoss<double>(pred, target, 1.0, &grad), (0.125 + 0.125 + 2.5 + 1.5) / 4);
  EXPECT_DOUBLE_EQ(grad(0, 0), 0.5 / 4);
  EXPECT_DOUBLE_EQ(grad(0, 2), 1.0 / 4);   // clipped at delta
  EXPECT_DOUBLE_EQ(grad(0, 3), -1.0 / 4);
  // Inside delta it is half the mean squared error.
  EXPECT_DOUBLE_EQ(HuberLoss<double>(pred.leftCols(2), target.leftCols(2), 10.0, nullptr),
                   0.5 * MseLoss<double>(pred.leftCols(2), target.leftCols(2), nullptr));
  Rng rng(9);
  for (double delta : {0.3, 1.0, 5.0}) {
    MatD p = testing::RandomMatrix(&rng, 2, 7, 2.0);
    const MatD t = testing::RandomMatrix(&rng, 2, 7);
    HuberLoss<double>(p, t, delta, &grad);
    auto f = [&]() { return HuberLoss<double>(p, t, delta, nullptr); };
    EXPECT_LT(testing::MaxRelError(testing::Flat(grad), testing::NumericGrad(f, p.data(), p.size())),
              testing::kGradTol)
        << delta;
  }
}

}  // namespace
}  // namespace cemrrl::nn
