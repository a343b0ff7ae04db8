#include "cemrrl/nn/layer_norm.h"

#include <gtest/gtest.h>

#include "grad_check.h"

namespace cemrrl::nn {
namespace {

using testing::MatD;

TEST(LayerNormTest, NormalisesEachSample) {
  ParamLayout layout;
  LayerNorm<double> ln(&layout, "ln", 8);
  ParamBuffer<double> p(layout);
  ln.Init(&p);
  Rng rng(1);
  const MatD x = testing::RandomMatrix(&rng, 8, 5, 3.0).array() + 2.0;
  MatD y;
  LayerNormCache<double> cache;
  ln.Forward(p, x, &y, &cache);
  for (int j = 0; j < 5; ++j) {
    EXPECT_NEAR(y.col(j).mean(), 0.0, 1e-12);
    // Biased variance 1 up to eps: var / (var + eps).
    const double var = (x.col(j).array() - x.col(j).mean()).square().mean();
    EXPECT_NEAR(y.col(j).squaredNorm() / 8, var / (var + kLayerNormEps), 1e-12);
  }
}

TEST(LayerNormTest, GradientsMatchFiniteDifferences) {
  ParamLayout layout;
  LayerNorm<double> ln(&layout, "ln", 6);
  ParamBuffer<double> p(layout);
  Rng rng(2);
  // Non-trivial gain and bias so their gradients matter.
  p.values() = testing::Flat(testing::RandomMatrix(&rng, p.size(), 1));
  MatD x = testing::RandomMatrix(&rng, 6, 4);
  const MatD r = testing::RandomMatrix(&rng, 6, 4);
  auto loss = [&]() {
    MatD y;
    LayerNormCache<double> c;
    ln.Forward(p, x, &y, &c);
    return (y.array() * r.array()).sum();
  };
  MatD y, dx;
  LayerNormCache<double> cache;
  ln.Forward(p, x, &y, &cache);
  ln.Backward(&p, cache, r, &dx);
  EXPECT_LT(testing::MaxRelError(p.grads(), testing::NumericGrad(loss, p.values().data(), p.size())),
            testing::kGradTol);
  EXPECT_LT(testing::MaxRelError(testing::Flat(dx), testing::NumericGrad(loss, x.data(), x.size())),
            testing::kGradTol);
}

TEST(LayerNormTest, InPlaceForwardAndBackwardMatch) {
  ParamLayout layout;
  LayerNorm<double> ln(&layout, "ln", 5);
  ParamBuffer<double> p(layout);
  ln.Init(&p);
  Rng rng(3);
  const MatD x = testing::RandomMatrix(&rng, 5, 3);
  const MatD dy = testing::RandomMatrix(&rng, 5, 3);
  MatD y, dx;
  LayerNormCache<double> c1, c2;
  ln.Forward(p, x, &y, &c1);
  ln.Backward(&p, c1, dy, &dx);
  MatD z = x;
  ln.Forward(p, z, &z, &c2);
  MatD d = dy;
  ln.Backward(&p, c2, d, &d);
  EXPECT_LT((z - y).norm(), 1e-14);
  EXPECT_LT((d - dx).norm(), 1e-14);
}

}  // namespace
}  // namespace cemrrl::nn
