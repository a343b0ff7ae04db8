#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cemrrl/planner/crowd_forecast.h"
#include "cemrrl/planner/planner_policy.h"
#include "cemrrl/planner/team_planner.h"
#include "cemrrl/sim/env.h"
#include "cemrrl/sim/scenario.h"

namespace cemrrl::planner {
namespace {

sim::WorldModel Scenario(const std::string& spec) {
  Result<sim::WorldModel> m = sim::MakeScenario(spec);
  EXPECT_TRUE(m.ok()) << m.status().message();
  return *m;
}

// The robots in the default layout (travel along +y), placed by hand.
void PlaceRobots(const sim::WorldModel& model, sim::Vec2 leader, sim::Vec2 goal,
                 sim::WorldState* s) {
  s->layout_angle = 0.0;
  s->formation_world = model.formation_offsets;
  s->robots[0].position = leader;
  s->robots[0].goal = goal;
  for (int f = 1; f < sim::kNumRobots; ++f) {
    s->robots[f].position = leader + model.formation_offsets[f - 1];
    s->robots[f].goal = goal + model.formation_offsets[f - 1];
  }
  for (sim::Agent& r : s->robots) {
    r.velocity = {};
    r.heading = std::atan2(goal.y - leader.y, goal.x - leader.x);
  }
}

void PlacePedestrian(sim::WorldState* s, int j, sim::Vec2 position, sim::Vec2 velocity,
                     sim::Vec2 goal, bool stopped) {
  sim::Agent& h = s->humans[j];
  h.position = position;
  h.velocity = velocity;
  h.goal = goal;
  h.start = position;
  s->human_stopped[j] = stopped;
}

// Plays the oracle to the end of the episode; returns the leader's positions.
std::vector<sim::Vec2> PlayOracle(sim::Env* env, const PlannerParams& params) {
  OraclePolicy oracle(env->model(), params);
  std::vector<sim::Vec2> leader{env->state().robots[0].position};
  while (!env->done()) {
    env->Step(oracle.Act(*env));
    leader.push_back(env->state().robots[0].position);
  }
  return leader;
}

TEST(CrowdForecast, ExactMatchesTheSimulatorBitForBitWithScriptedEvents) {
  for (const char* spec : {"sudden_stop(humans=5,profile=paper)", "reversal(humans=5,profile=paper)",
                           "circle_crossing(humans=9,profile=paper)"}) {
    const sim::WorldModel model = Scenario(spec);
    sim::Env env(model, 1234);
    // A few steps in, so that the scripted event falls inside the horizon.
    for (int k = 0; k < 4 && !env.done(); ++k) env.Step(sim::JointAction{});
    ASSERT_FALSE(env.done()) << spec;
    sim::OrcaSolver orca(sim::PedestrianOrcaParams(model));
    CrowdForecast f;
    const int horizon = 40;
    Forecast(model, env.state(), CrowdModel::kExact, horizon, &orca, &f);
    // The robots stand still far from everyone: whatever they do, pedestrians ignore them.
    for (int k = 0; k < horizon; ++k) {
      for (int j = 0; j < f.humans; ++j) {
        ASSERT_EQ(f.position(k, j).x, env.state().humans[j].position.x) << spec << " k " << k;
        ASSERT_EQ(f.position(k, j).y, env.state().humans[j].position.y) << spec << " k " << k;
      }
      sim::WorldState& s = env.mutable_state();
      for (int i = 0; i < sim::kNumRobots; ++i) s.robots[i].position = {100.0 + 5 * i, 100.0};
      if (env.done()) break;
      env.Step(sim::JointAction{});
      for (int j = 0; j < f.humans; ++j) {
        ASSERT_EQ(f.velocity(k, j).x, env.state().humans[j].velocity.x) << spec << " k " << k;
        ASSERT_EQ(f.velocity(k, j).y, env.state().humans[j].velocity.y) << spec << " k " << k;
      }
    }
  }
}

TEST(CrowdForecast, ConstantVelocityExtrapolatesAndOrcaIgnoresScriptedEvents) {
  const sim::WorldModel model = Scenario("sudden_stop(humans=5,profile=paper)");
  sim::Env env(model, 7);
  sim::OrcaSolver orca(sim::PedestrianOrcaParams(model));
  CrowdForecast cv, orca_f, exact;
  Forecast(model, env.state(), CrowdModel::kConstantVelocity, 8, nullptr, &cv);
  for (int j = 0; j < cv.humans; ++j) {
    const sim::Agent& h = env.state().humans[j];
    EXPECT_DOUBLE_EQ(cv.position(8, j).x, h.position.x + h.velocity.x * 8 * model.time_step);
  }
  // From rest, the ORCA model (no goals) keeps everyone where they are; the truth moves.
  Forecast(model, env.state(), CrowdModel::kOrca, 8, &orca, &orca_f);
  Forecast(model, env.state(), CrowdModel::kExact, 8, &orca, &exact);
  double moved_orca = 0.0, moved_exact = 0.0;
  for (int j = 0; j < exact.humans; ++j) {
    moved_orca += sim::Norm(orca_f.position(8, j) - orca_f.position(0, j));
    moved_exact += sim::Norm(exact.position(8, j) - exact.position(0, j));
  }
  EXPECT_LT(moved_orca, 1e-9);
  EXPECT_GT(moved_exact, 1.0);
}

TEST(TeamPlanner, OracleFindsTheWayAroundAPedestrianStandingOnTheStraightLine) {
  const sim::WorldModel model = Scenario("circle_crossing(humans=1,profile=paper)");
  sim::Env env(model, 11);
  sim::WorldState& s = env.mutable_state();
  PlaceRobots(model, {0.0, -4.0}, {0.0, 4.0}, &s);
  PlacePedestrian(&s, 0, {0.0, 0.0}, {}, {0.0, 0.0}, /*stopped=*/true);
  // The formation law alone drives the leader into it.
  TeamPlanner planner(model, PlannerParams{});
  CrowdForecast f;
  sim::OrcaSolver orca(sim::PedestrianOrcaParams(model));
  Forecast(model, s, CrowdModel::kExact, 40, &orca, &f);
  std::vector<double> straight(40 * 6, 0.0);
  for (int k = 0; k < 40; ++k) straight[k * 6] = straight[k * 6 + 2] = straight[k * 6 + 4] = 1.0;
  PlannerParams long_horizon;
  long_horizon.horizon = 40;
  CrowdForecast empty = f;
  empty.humans = 0;
  const TeamPlanner judge(model, long_horizon);
  EXPECT_GT(judge.Cost(s, f, straight), judge.Cost(s, empty, straight) + 50.0);

  const std::vector<sim::Vec2> leader = PlayOracle(&env, PlannerParams{});
  EXPECT_EQ(env.metrics().outcome, sim::Outcome::kSuccess);
  double closest = 1e9;
  for (const sim::Vec2& p : leader) closest = std::min(closest, sim::Norm(p));
  EXPECT_GT(closest, 0.6);  // it went around: both radii
}

TEST(TeamPlanner, OracleWaitsForAPlatoonCrossingInFront) {
  const sim::WorldModel model = Scenario("circle_crossing(humans=3,profile=paper)");
  sim::Env env(model, 12);
  sim::WorldState& s = env.mutable_state();
  PlaceRobots(model, {0.0, -1.2}, {0.0, 4.0}, &s);
  // Three pedestrians in a row at walking pace, crossing the leader's path from its left
  // within the next three seconds; it cannot outrun them to the right at their own speed.
  for (int j = 0; j < 3; ++j) {
    PlacePedestrian(&s, j, {-1.0 - 0.8 * j, 0.0}, {1.0, 0.0}, {30.0, 0.0}, false);
  }
  const std::vector<sim::Vec2> leader = PlayOracle(&env, PlannerParams{});
  EXPECT_EQ(env.metrics().outcome, sim::Outcome::kSuccess);
  // One second in (4 steps), the platoon is in front of it: it has not stepped into its path.
  ASSERT_GT(leader.size(), 5u);
  EXPECT_LT(leader[4].y, -0.55);
}

TEST(TeamPlanner, SameEpisodeSamePlan) {
  const sim::WorldModel model = Scenario("circle_crossing(humans=5,profile=paper)");
  std::vector<std::vector<sim::Vec2>> runs;
  for (int r = 0; r < 2; ++r) {
    sim::Env env(model, 99);
    PlannerParams p;
    p.samples = 32;
    runs.push_back(PlayOracle(&env, p));
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (size_t k = 0; k < runs[0].size(); ++k) {
    ASSERT_EQ(runs[0][k].x, runs[1][k].x) << k;
    ASSERT_EQ(runs[0][k].y, runs[1][k].y) << k;
  }
}

TEST(TeamPlanner, PerceivedPlannerCrossesACrowd) {
  const sim::WorldModel model = Scenario("circle_crossing(humans=5,profile=paper)");
  int successes = 0;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    sim::Env env(model, 2000000000ULL + seed);
    PlannerParams p;
    p.samples = 64;
    PerceivedPlannerPolicy planner(model, p, CrowdModel::kConstantVelocity,
                                   sim::TrackerSettings{});
    while (!env.done()) env.Step(planner.Act(env));
    successes += env.metrics().outcome == sim::Outcome::kSuccess;
  }
  EXPECT_GE(successes, 7);
}

TEST(TeamPlanner, BadParametersAreOneLineErrors) {
  const auto error = [](PlannerParams p) { return ValidatePlannerParams(p).message(); };
  PlannerParams p;
  EXPECT_TRUE(ValidatePlannerParams(p).ok());
  p.horizon = 0;
  EXPECT_EQ(error(p), "planner horizon: must be >= 1, got 0");
  p = {};
  p.samples = 0;
  EXPECT_EQ(error(p), "planner samples: must be >= 1, got 0");
  p = {};
  p.elites = p.samples + 1;
  EXPECT_NE(error(p).find("planner elites: must be in [1, samples]"), std::string::npos);
  p = {};
  p.formation_cost = std::nan("");
  EXPECT_EQ(error(p), "planner formation_cost: must be finite and >= 0, got nan");
  p = {};
  p.clearance = -1;
  EXPECT_EQ(error(p), "planner clearance: must be finite and >= 0, got -1");
}

}  // namespace
}  // namespace cemrrl::planner
