#include "cemrrl/sim/geometry.h"

#include <gtest/gtest.h>

#include <numbers>

#include "cemrrl/base/rng.h"

namespace cemrrl::sim {
namespace {

TEST(MinDistanceOverStep, CatchesPassThroughThatEndpointsMiss) {
  // Relative position (−1, 0.1) moving by (2, 0): both ends are ~1 m apart, but the
  // agents pass within 0.1 m at mid-step.
  const Vec2 p{-1.0, 0.1};
  const Vec2 d{2.0, 0.0};
  EXPECT_GT(Norm(p), 1.0);
  EXPECT_GT(Norm(p + d), 1.0);
  EXPECT_NEAR(MinDistanceOverStep(p, d), 0.1, 1e-12);
}

TEST(MinDistanceOverStep, ClampsToStepEnds) {
  // Moving away: closest at s = 0. Not yet arrived: closest at s = 1. Still: |p|.
  EXPECT_NEAR(MinDistanceOverStep({1.0, 0.0}, {0.5, 0.0}), 1.0, 1e-12);
  EXPECT_NEAR(MinDistanceOverStep({-3.0, 0.0}, {1.0, 0.0}), 2.0, 1e-12);
  EXPECT_NEAR(MinDistanceOverStep({0.3, 0.4}, {0.0, 0.0}), 0.5, 1e-12);
}

TEST(MinDistanceOverStep, NeverAboveSampledDistances) {
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const Vec2 p{rng.Uniform(-2, 2), rng.Uniform(-2, 2)};
    const Vec2 d{rng.Uniform(-2, 2), rng.Uniform(-2, 2)};
    const double m = MinDistanceOverStep(p, d);
    double sampled = 1e9;
    for (int k = 0; k <= 100; ++k) sampled = std::min(sampled, Norm(p + d * (k / 100.0)));
    EXPECT_LE(m, sampled + 1e-12);
    EXPECT_GE(m, sampled - 0.05 * Norm(d));  // sampling resolution
  }
}

TEST(Rotate, QuarterTurnAndNormPreserved) {
  const Vec2 r = Rotate({1.0, 0.0}, std::numbers::pi / 2);
  EXPECT_NEAR(r.x, 0.0, 1e-12);
  EXPECT_NEAR(r.y, 1.0, 1e-12);
  const Vec2 v{3.0, -4.0};
  const Vec2 w = Rotate(v, 1.234);
  EXPECT_NEAR(Norm(w), 5.0, 1e-12);
  EXPECT_NEAR(Det(v, w) / 25.0, std::sin(1.234), 1e-12);  // counter-clockwise
  const Vec2 back = Rotate(w, -1.234);
  EXPECT_NEAR(back.x, v.x, 1e-12);
  EXPECT_NEAR(back.y, v.y, 1e-12);
}

TEST(ClipNorm, ClipsLongKeepsShort) {
  const Vec2 c = ClipNorm({3.0, 4.0}, 1.0);
  EXPECT_NEAR(Norm(c), 1.0, 1e-12);
  EXPECT_NEAR(c.x, 0.6, 1e-12);
  EXPECT_NEAR(c.y, 0.8, 1e-12);
  const Vec2 s{0.3, -0.2};
  EXPECT_EQ(ClipNorm(s, 1.0), s);
  EXPECT_EQ(ClipNorm(Vec2{}, 1.0), Vec2{});
}

TEST(Normalized, ZeroStaysZero) {
  EXPECT_EQ(Normalized(Vec2{}), Vec2{});
  EXPECT_NEAR(Norm(Normalized({-2.0, 7.0})), 1.0, 1e-12);
}

}  // namespace
}  // namespace cemrrl::sim
