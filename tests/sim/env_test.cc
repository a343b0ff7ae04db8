// Env and EnvBatch: seeding, metrics, observations, no allocation in steady state.
#include "cemrrl/sim/env.h"

#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>
#include <vector>

#include <gtest/gtest.h>

#include "cemrrl/sim/scenario.h"

// Counts heap allocations of this test binary (the no-allocation test reads it).
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace cemrrl::sim {
namespace {

JointAction RandomAction(Rng& rng) {
  JointAction a;
  for (double& x : a) x = rng.Uniform(-1.0, 1.0);
  return a;
}

// Positions of every agent over `steps` random steps (resetting on done).
std::vector<double> Trajectory(const WorldModel& m, uint64_t seed, int steps) {
  Env env(m, seed);
  Rng actions(5);
  std::vector<double> out;
  for (int t = 0; t < steps; ++t) {
    if (env.done()) env.Reset();
    const StepResult r = env.Step(RandomAction(actions));
    for (const Agent& a : env.state().robots) out.insert(out.end(), {a.position.x, a.position.y});
    for (const Agent& a : env.state().humans) out.insert(out.end(), {a.position.x, a.position.y});
    out.push_back(r.rewards[0]);
  }
  return out;
}

TEST(EnvTest, SameSeedSameTrajectoryDifferentSeedDifferent) {
  const WorldModel m = *MakeScenario("circle_crossing");
  const std::vector<double> a = Trajectory(m, 42, 200);
  EXPECT_EQ(a, Trajectory(m, 42, 200));
  EXPECT_NE(a, Trajectory(m, 43, 200));
}

TEST(EnvTest, BatchSeedsBasePlusIndex) {
  const WorldModel m = *MakeScenario("circle_crossing");
  EnvBatch batch(m, 3, 100);
  ASSERT_EQ(batch.size(), 3);
  for (int i = 0; i < 3; ++i) {
    Env single(m, 100 + i);
    EXPECT_EQ(batch.env(i).state().humans[0].position, single.state().humans[0].position);
  }
  EXPECT_NE(batch.env(0).state().humans[0].position, batch.env(1).state().humans[0].position);
}

TEST(EnvTest, MetricsAccumulateOverTheEpisode) {
  const WorldModel m = *MakeScenario("circle_crossing(noise=0)");
  Env env(m, 7);
  Rng actions(3);
  std::array<double, kNumRobots> ret{}, path{};
  double fe_sum = 0.0, min_sep = 1e9;
  int steps = 0;
  while (!env.done()) {
    std::array<Vec2, kNumRobots> before;
    for (int i = 0; i < kNumRobots; ++i) before[i] = env.state().robots[i].position;
    const StepResult r = env.Step(RandomAction(actions));
    ++steps;
    fe_sum += 0.5 * (r.formation_error[0] + r.formation_error[1]);
    for (int i = 0; i < kNumRobots; ++i) {
      ret[i] += r.rewards[i];
      path[i] += Norm(env.state().robots[i].position - before[i]);
      min_sep = std::min(min_sep, r.d_min[i]);
    }
  }
  const EpisodeMetrics& em = env.metrics();
  EXPECT_EQ(em.outcome, env.state().outcome);
  EXPECT_EQ(em.steps, steps);
  EXPECT_DOUBLE_EQ(em.nav_time, steps * 0.25);
  EXPECT_NEAR(em.afe, fe_sum / steps, 1e-9);
  EXPECT_DOUBLE_EQ(em.min_separation, min_sep);
  for (int i = 0; i < kNumRobots; ++i) {
    EXPECT_NEAR(em.ext_return[i], ret[i], 1e-9);
    EXPECT_NEAR(em.path_length[i], path[i], 1e-9);
  }
  env.Reset();
  EXPECT_EQ(env.metrics().steps, 0);
  EXPECT_EQ(env.metrics().outcome, Outcome::kRunning);
}

TEST(EnvTest, NumericalTroubleIsCountedAndEndsTheEpisode) {
  Env env(*MakeScenario("circle_crossing"), 2);
  JointAction bad{};
  bad[3] = std::numeric_limits<double>::infinity();
  const StepResult r = env.Step(bad);
  EXPECT_TRUE(r.numerical_error);
  EXPECT_TRUE(env.done());
  EXPECT_EQ(env.metrics().numerical_errors, 1);
  std::vector<float> obs(env.mlp_obs_dim());
  env.MlpObs(0, obs);  // the state did not move, so the last observation stays finite
  for (float x : obs) EXPECT_TRUE(std::isfinite(x));
  env.Reset();
  EXPECT_FALSE(env.done());
  EXPECT_EQ(env.metrics().numerical_errors, 0);
}

TEST(EnvTest, ObservationsHaveTheDocumentedSizes) {
  Env env(*MakeScenario("circle_crossing(humans=7,k_nearest=5)"), 1);
  EXPECT_EQ(env.mlp_obs_dim(), kSelfDim + 7 * kRowDim);
  EXPECT_EQ(env.attention_obs_dim(), kSelfDim + 9 * kRowDim);
  std::vector<float> obs(env.mlp_obs_dim(), std::nanf(""));
  env.MlpObs(2, obs);
  for (float x : obs) EXPECT_TRUE(std::isfinite(x));
}

TEST(EnvTest, StepDoesNotAllocateInSteadyState) {
  Env env(*MakeScenario("circle_crossing(humans=9)"), 3);
  Rng actions(1);
  std::vector<float> obs(env.mlp_obs_dim()), joint(kJointDim);
  for (int t = 0; t < 300; ++t) {  // warm-up: every buffer reaches its size
    if (env.done()) env.Reset();
    env.Step(RandomAction(actions));
  }
  const long before = g_allocations.load();
  for (int t = 0; t < 1000; ++t) {
    if (env.done()) env.Reset();
    env.Step(RandomAction(actions));
    env.MlpObs(0, obs);
    env.JointObs(joint);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

}  // namespace
}  // namespace cemrrl::sim
