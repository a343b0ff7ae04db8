// Demonstrations from either teacher: the pairs are each robot's own observation beside the
// teacher's action for it, and the oracle labels states a student reaches.
#include "cemrrl/learner/demonstrations.h"

#include <gtest/gtest.h>

#include <cmath>

#include "cemrrl/nn/policy.h"
#include "cemrrl/sim/observation.h"
#include "cemrrl/sim/scenario.h"

namespace cemrrl::learner {
namespace {

sim::WorldModel World() {
  Result<sim::WorldModel> m = sim::MakeScenario("circle_crossing(humans=3,profile=paper)");
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return *m;
}

// Three small untrained policies acting deterministically: a student whose states two teachers
// (or two label rules) can both label.
struct Student {
  std::array<std::unique_ptr<nn::Policy>, nn::kRobots> policies;
  std::array<nn::Policy*, nn::kRobots> robots{};
  Student(const sim::WorldModel& model, uint64_t seed) {
    nn::ActorConfig config;
    config.encoder.obs_dim = sim::MlpObsDim(model.k_nearest);
    config.hidden = {8};
    for (int r = 0; r < nn::kRobots; ++r) {
      policies[r] = std::make_unique<nn::Policy>(config, seed + r);
      robots[r] = policies[r].get();
    }
  }
};

TEST(Demonstrations, TheOracleSucceedsAndLabelsEveryStepOfItsEpisodes) {
  const sim::WorldModel model = World();
  nn::Demonstrations demos;
  Teacher oracle;
  oracle.kind = Teacher::Kind::kOracle;
  const int succeeded = CollectDemonstrations(model, false, oracle, 3, 77, &demos);
  EXPECT_EQ(succeeded, 3);  // the oracle knows the crowd's future: 3 pedestrians never stop it
  EXPECT_EQ(demos.episodes, 3);
  ASSERT_GT(demos.size, 0);
  for (int r = 0; r < nn::kRobots; ++r) {
    EXPECT_EQ(demos.obs[r].size(), static_cast<size_t>(demos.size * demos.obs_dim));
    ASSERT_EQ(demos.action[r].size(), static_cast<size_t>(demos.size * nn::kActionDim));
    for (float a : demos.action[r]) {
      ASSERT_TRUE(std::isfinite(a));
      EXPECT_LE(std::abs(a), 1.0f);
    }
  }
}

TEST(Demonstrations, EliteMeanLabelsDifferFromTheExecutedActionsButNotTheStates) {
  const sim::WorldModel model = World();
  // The same student acts for both label rules, so both see the same states.
  Student student(model, 5);
  Teacher best, mean;
  best.kind = mean.kind = Teacher::Kind::kOracle;
  mean.planner_elite_mean = true;
  nn::Demonstrations a, b;
  CollectDemonstrations(model, false, best, 1, 78, &a, &student.robots);
  CollectDemonstrations(model, false, mean, 1, 78, &b, &student.robots);
  ASSERT_EQ(a.size, b.size);
  EXPECT_EQ(a.obs[0], b.obs[0]);
  EXPECT_NE(a.action[0], b.action[0]);
}

TEST(Demonstrations, ThePerceivedPlannerLabelsFromWhatTheRobotsPerceive) {
  // Noisy, tracked perception: the perceived planner and the oracle disagree on the same
  // states (the oracle reads the truth), and the perceived planner still crosses 3 pedestrians.
  Result<sim::WorldModel> m = sim::MakeScenario(
      "circle_crossing(humans=3,profile=paper,perception_filter=0.2,"
      "tracker_prediction=measured_velocity)");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  Teacher perceived, oracle;
  perceived.kind = Teacher::Kind::kPerceivedPlanner;
  oracle.kind = Teacher::Kind::kOracle;
  nn::Demonstrations own;
  EXPECT_GE(CollectDemonstrations(*m, false, perceived, 3, 80, &own), 2);
  Student student(*m, 9);
  nn::Demonstrations a, b;
  CollectDemonstrations(*m, false, perceived, 1, 81, &a, &student.robots);
  CollectDemonstrations(*m, false, oracle, 1, 81, &b, &student.robots);
  ASSERT_EQ(a.size, b.size);
  EXPECT_EQ(a.obs[1], b.obs[1]);
  EXPECT_NE(a.action[1], b.action[1]);
}

TEST(Demonstrations, TheControllersEpisodesAreKeptOnlyWhenItSucceeds) {
  const sim::WorldModel model = World();
  nn::Demonstrations demos;
  const int succeeded = CollectDemonstrations(model, false, Teacher{}, 4, 79, &demos);
  EXPECT_EQ(demos.episodes, succeeded);
}

}  // namespace
}  // namespace cemrrl::learner
