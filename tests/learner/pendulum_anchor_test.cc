// The SAC anchor: the pendulum's dynamics match Pendulum-v1 step for step, and on a tiny
// budget our SAC core learns to swing the pendulum up far better than random actions do.
#include "cemrrl/learner/pendulum_anchor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace cemrrl::learner {
namespace {

// One step by hand from Gym's Pendulum-v1 source: the reward is the cost of the state before
// the step, and th_dot is clipped before th is integrated.
TEST(Pendulum, StepMatchesPendulumV1) {
  Pendulum p;
  p.Set(2.5 * std::numbers::pi, 7.9);  // angle 0.5 pi after normalising; near the speed limit
  const double u = 2.0 * 0.6;
  const double th = 0.5 * std::numbers::pi;
  const double want_reward = -(th * th + 0.1 * 7.9 * 7.9 + 0.001 * u * u);
  double want_dot = 7.9 + (3 * 10.0 / 2 * std::sin(2.5 * std::numbers::pi) + 3.0 * u) * 0.05;
  want_dot = std::min(want_dot, 8.0);
  EXPECT_NEAR(p.Step(0.6), want_reward, 1e-12);
  EXPECT_NEAR(p.theta_dot(), want_dot, 1e-12);
  EXPECT_DOUBLE_EQ(want_dot, 8.0);  // the clip was exercised
  EXPECT_NEAR(p.theta(), 2.5 * std::numbers::pi + want_dot * 0.05, 1e-12);
  float obs[3];
  p.Observe(obs);
  EXPECT_NEAR(obs[0], std::cos(p.theta()), 1e-6);
  EXPECT_NEAR(obs[1], std::sin(p.theta()), 1e-6);
  EXPECT_NEAR(obs[2], 8.0, 1e-6);
  Pendulum a, b;
  a.Set(0.3, -1.0);
  b.Set(0.3, -1.0);
  EXPECT_EQ(a.Step(5.0), b.Step(1.0));  // actions beyond the bound are clipped
  EXPECT_EQ(a.theta_dot(), b.theta_dot());
}

TEST(PendulumAnchor, SacLearnsFarBetterThanRandomOnATinyBudget) {
  PendulumAnchorOptions o;
  o.seed = 7;
  o.steps = 6000;
  o.eval_every = 6000;
  o.eval_episodes = 4;
  o.hidden = {64, 64};
  const std::vector<PendulumEval> evals = RunPendulumAnchor(o);
  ASSERT_EQ(evals.size(), 2u);
  const double random = RandomPendulumReturn(8, 40);
  EXPECT_LT(random, -900.0);  // swinging at random stays far from upright
  EXPECT_GT(evals.back().mean_return, random + 600.0)
      << "untrained " << evals.front().mean_return << ", trained " << evals.back().mean_return
      << ", random " << random;
}

}  // namespace
}  // namespace cemrrl::learner
