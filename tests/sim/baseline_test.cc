#include "cemrrl/sim/baseline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "cemrrl/sim/scenario.h"

namespace cemrrl::sim {
namespace {

constexpr double kPi = std::numbers::pi;

WorldModel MakeModel(const std::string& spec) {
  Result<WorldModel> m = MakeScenario(spec);
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return m.ok() ? *m : WorldModel{};
}

Agent RobotFacing(double heading) {
  Agent a;
  a.heading = heading;
  return a;
}

TEST(Baseline, UnicycleTurnsTowardTheVelocityAndDrivesItsProjection) {
  const WorldModel m = MakeModel("circle_crossing(humans=5)");
  ASSERT_EQ(m.kinematics, Kinematics::kUnicycle);
  // Straight ahead: full projection, no turn.
  std::array<double, 2> a = VelocityToAction(m, RobotFacing(0.0), {0.5, 0.0});
  EXPECT_NEAR(a[0], 0.5 / m.v_max, 1e-12);
  EXPECT_NEAR(a[1], 0.0, 1e-12);
  // 90° to the left: no forward part, turn left at the clipped rate.
  a = VelocityToAction(m, RobotFacing(0.0), {0.0, 1.0});
  EXPECT_NEAR(a[0], 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(a[1], 1.0);
  // Small angle: w = error / Δt, unclipped; heading wraps across ±π.
  a = VelocityToAction(m, RobotFacing(kPi - 0.05), {-1.0, -0.05});
  const double err = std::atan2(-0.05, -1.0) - (kPi - 0.05) + 2 * kPi;
  EXPECT_NEAR(a[1], err / m.time_step / m.w_max, 1e-9);
  EXPECT_GT(a[1], 0.0);
  EXPECT_NEAR(a[0], std::cos(err) * std::hypot(1.0, 0.05) / m.v_max, 1e-9);
  // Behind: drives backwards while turning.
  a = VelocityToAction(m, RobotFacing(0.0), {-0.6, -0.1});
  EXPECT_LT(a[0], 0.0);
  EXPECT_EQ(std::abs(a[1]), 1.0);
}

TEST(Baseline, HolonomicActionReproducesTheVelocity) {
  const WorldModel m = MakeModel("circle_crossing(humans=5,profile=reference)");
  ASSERT_EQ(m.kinematics, Kinematics::kHolonomic);
  Rng rng(3);
  for (int k = 0; k < 100; ++k) {
    const Vec2 u = ClipNorm({rng.Uniform(-1, 1), rng.Uniform(-1, 1)}, m.v_max);
    const std::array<double, 2> a = VelocityToAction(m, RobotFacing(rng.Uniform(-3, 3)), u);
    EXPECT_LE(std::abs(a[0]), 1.0);
    const Vec2 cmd = ActionToCommand(m, a[0], a[1]);
    EXPECT_NEAR(cmd.x, u.x, 1e-9);
    EXPECT_NEAR(cmd.y, u.y, 1e-9);
  }
}

TEST(Baseline, WithoutPedestriansReachesTheGoalInFormation) {
  WorldModel m = MakeModel("circle_crossing(humans=0)");
  for (Profile profile : {Profile::kPaper, Profile::kReference}) {
    m = MakeModel(profile == Profile::kPaper ? "circle_crossing(humans=0)"
                                             : "circle_crossing(humans=0,profile=reference)");
    FormationBaseline baseline(m);
    const std::vector<EpisodeMetrics> eps =
        RunEpisodes(m, 10, 77, [&](const Env& env) { return baseline.Act(env); });
    for (const EpisodeMetrics& e : eps) {
      EXPECT_EQ(e.outcome, Outcome::kSuccess);
      EXPECT_LT(e.nav_time, 14.0);
      EXPECT_LT(e.afe, 0.8);
    }
  }
}

TEST(Baseline, FollowersTrackASteadyLeader) {
  const WorldModel m = MakeModel("circle_crossing(humans=0)");
  FormationBaseline baseline(m);
  Env env(m, 5);
  for (int t = 0; t < 24 && !env.done(); ++t) env.Step(baseline.Act(env));
  ASSERT_FALSE(env.done());
  EXPECT_LT(FormationError(env.state(), 1), 0.35);
  EXPECT_LT(FormationError(env.state(), 2), 0.35);
  // Free space: the leader's ORCA velocity is its preferred one, toward the goal.
  const std::array<Vec2, kNumRobots> u = baseline.DesiredVelocities(env.state());
  const Agent& leader = env.state().robots[0];
  EXPECT_GT(Dot(Normalized(u[0]), Normalized(leader.goal - leader.position)), 0.99);
}

TEST(Baseline, SafetyFilterBacksAwayFromAHeadOnPedestrian) {
  const WorldModel m = MakeModel("circle_crossing(humans=1)");
  Env env(m, 9);
  WorldState& s = env.mutable_state();
  s.robots[0].position = {0, 0};
  s.robots[0].velocity = {0.5, 0};
  s.robots[0].heading = 0.0;
  s.robots[0].goal = {6, 0};
  s.robots[1].position = {-4, 4};
  s.robots[2].position = {-4, -4};
  s.humans[0].position = {1.0, 0.0};  // 0.4 m gap, closing at ≥ 1 m/s
  s.humans[0].velocity = {-1.0, 0.0};
  FormationBaseline baseline(m);
  const JointAction a = baseline.Act(env);
  EXPECT_LT(a[0], -0.5);  // backs up: every forward speed collides within safety_ttc
  // The filter is what keeps it off the pedestrian: without it ORCA's velocity is
  // projected on the heading and the time to collision is short.
  BaselineParams no_filter;
  no_filter.safety_ttc = 0.0;
  FormationBaseline unfiltered(m, no_filter);
  EXPECT_GT(unfiltered.Act(env)[0], a[0]);
}

TEST(Baseline, MostlySucceedsWithFivePedestriansAndStaysFinite) {
  const WorldModel m = MakeModel("circle_crossing(humans=5)");
  FormationBaseline baseline(m);
  const std::vector<EpisodeMetrics> eps = RunEpisodes(
      m, 100, EvalSeed(5), [&](const Env& env) {
        const JointAction a = baseline.Act(env);
        for (double x : a) EXPECT_TRUE(std::isfinite(x) && std::abs(x) <= 1.0);
        return a;
      });
  const EvalRow row = Summarize("ORCA-formation", 5, eps);
  // Measured ≈ 0.85 over 1000 episodes; 0.6 leaves room for simulator changes.
  EXPECT_GT(row.success, 0.6);
  EXPECT_TRUE(std::isfinite(row.nav_time));
  EXPECT_TRUE(std::isfinite(row.afe));
  for (const EpisodeMetrics& e : eps) {
    EXPECT_EQ(e.numerical_errors, 0);
    EXPECT_TRUE(std::isfinite(e.afe));
    for (double len : e.path_length) EXPECT_TRUE(std::isfinite(len));
  }
}

TEST(Baseline, EvaluateBaselineRowsAndBadProfile) {
  Result<std::vector<EvalRow>> rows = EvaluateBaseline({5, 7}, 20, kEvalSeedBase);
  ASSERT_TRUE(rows.ok()) << rows.status().ToString();
  ASSERT_EQ(rows->size(), 2u);
  EXPECT_EQ((*rows)[0].humans, 5);
  EXPECT_EQ((*rows)[1].humans, 7);
  EXPECT_EQ((*rows)[1].episodes, 20);
  EXPECT_EQ((*rows)[0].method, "ORCA-formation");
  EXPECT_NEAR((*rows)[0].success + (*rows)[0].collision + (*rows)[0].timeout, 1.0, 1e-12);
  EXPECT_FALSE(EvaluateBaseline({5}, 1, kEvalSeedBase, "bogus").ok());
}

// Residual mode: Env executes clip(controller on the robot's perception + scale·a).
std::vector<WorldState> StepBoth(Env& residual, Env& plain, FormationBaseline& baseline,
                                 const std::array<double, kActionDim>& a, double scale) {
  std::vector<WorldState> diverged;
  while (!residual.done() && !plain.done()) {
    JointAction r{}, executed = baseline.Act(plain);
    for (int i = 0; i < kNumRobots; ++i) {
      for (int k = 0; k < kActionDim; ++k) {
        r[i * kActionDim + k] = a[k];
        executed[i * kActionDim + k] =
            std::clamp(executed[i * kActionDim + k] + scale * a[k], -1.0, 1.0);
      }
    }
    residual.Step(r);
    plain.Step(executed);
    for (int i = 0; i < kNumRobots; ++i) {
      if (residual.state().robots[i].position.x != plain.state().robots[i].position.x ||
          residual.state().robots[i].heading != plain.state().robots[i].heading) {
        diverged.push_back(residual.state());
        return diverged;
      }
    }
  }
  EXPECT_EQ(residual.done(), plain.done());
  return diverged;
}

TEST(ResidualMode, ZeroResidualIsTheControllerWhenPerceptionIsExact) {
  const WorldModel plain_model = MakeModel("circle_crossing(humans=5,obs_noise=0)");
  const WorldModel residual_model =
      MakeModel("circle_crossing(humans=5,obs_noise=0,residual_scale=0.5)");
  FormationBaseline baseline(plain_model);
  for (uint64_t seed : {11u, 12u, 13u}) {
    Env residual(residual_model, seed), plain(plain_model, seed);
    EXPECT_TRUE(StepBoth(residual, plain, baseline, {0.0, 0.0}, 0.5).empty()) << seed;
    EXPECT_EQ(residual.metrics().outcome, plain.metrics().outcome);
    EXPECT_EQ(residual.metrics().steps, plain.metrics().steps);
  }
}

TEST(ResidualMode, TheResidualIsScaledAddedAndClipped) {
  const WorldModel plain_model = MakeModel("circle_crossing(humans=5,obs_noise=0)");
  const WorldModel residual_model =
      MakeModel("circle_crossing(humans=5,obs_noise=0,residual_scale=0.5)");
  FormationBaseline baseline(plain_model);
  Env residual(residual_model, 21), plain(plain_model, 21);
  EXPECT_TRUE(StepBoth(residual, plain, baseline, {0.4, -0.9}, 0.5).empty());
  // A residual that is ignored, or not scaled, would not track the plain env.
  Env scaled_wrong(residual_model, 21), reference(plain_model, 21);
  EXPECT_FALSE(StepBoth(scaled_wrong, reference, baseline, {0.4, -0.9}, 1.0).empty());
}

TEST(ResidualMode, TheControllerSeesThePerceptionNotTheTruth) {
  // With observation noise the controller acts on each robot's noisy perception, so a zero
  // residual departs from the privileged baseline; it still mostly succeeds.
  const WorldModel plain_model = MakeModel("circle_crossing(humans=5)");
  const WorldModel residual_model = MakeModel("circle_crossing(humans=5,residual_scale=1)");
  FormationBaseline baseline(plain_model);
  Env residual(residual_model, 31), plain(plain_model, 31);
  EXPECT_FALSE(StepBoth(residual, plain, baseline, {0.0, 0.0}, 1.0).empty());
  const std::vector<EpisodeMetrics> eps = RunEpisodes(
      residual_model, 100, EvalSeed(5), [](const Env&) { return JointAction{}; });
  EXPECT_GT(Summarize("residual-zero", 5, eps).success, 0.6);
}

TEST(ResidualMode, TheFilterChangesTheControllerRestartsEachEpisodeAndStepsOncePerStep) {
  const WorldModel m = MakeModel("circle_crossing(humans=5)");
  const TrackerSettings gain_02{0.2, TrackerPrediction::kLastVelocity};
  ResidualController raw(m, TrackerSettings{}), filtered(m, gain_02), fresh(m, gain_02);
  Env env(m, 41);
  const JointAction zero{};
  // Step 0: nothing to filter yet, so both act on the perception itself.
  EXPECT_EQ(raw.Executed(env, zero, 1.0), filtered.Executed(env, zero, 1.0));
  bool differed = false;
  for (int t = 0; t < 10 && !env.done(); ++t) {
    const JointAction a = filtered.Executed(env, zero, 1.0);
    EXPECT_EQ(filtered.Executed(env, zero, 1.0), a);  // same step: no second filter update
    differed = differed || a != raw.Executed(env, zero, 1.0);
    env.Step(a);
  }
  EXPECT_TRUE(differed);
  // A new episode starts the filter over: a controller that saw the last episode acts as a
  // fresh one throughout this one.
  env.Reset();
  for (int t = 0; t < 20 && !env.done(); ++t) {
    const JointAction a = filtered.Executed(env, zero, 1.0);
    ASSERT_EQ(a, fresh.Executed(env, zero, 1.0)) << "step " << t;
    env.Step(a);
  }
}

// Every spec is refused with a message that names `field`.
void ExpectRefused(std::initializer_list<const char*> specs, const std::string& field) {
  for (const char* bad : specs) {
    const Result<WorldModel> m = MakeScenario(bad);
    ASSERT_FALSE(m.ok()) << bad;
    EXPECT_NE(m.status().message().find(field), std::string::npos) << m.status().message();
  }
}

// A tracker in the perception (perception_filter) feeds the controller what its own filter
// (residual_filter) would, so the team with a zero residual acts the same; but the policy's
// views now read the estimate too, and it is closer to the truth than the raw perception.
TEST(PerceptionFilter, FeedsTheControllerWhatItsOwnFilterWouldAndThePolicyTheSame) {
  const WorldModel own = MakeModel("circle_crossing(humans=5,residual_scale=0.5,residual_filter=0.2)");
  const WorldModel tracked =
      MakeModel("circle_crossing(humans=5,residual_scale=0.5,perception_filter=0.2)");
  Env a(own, 53), b(tracked, 53);
  const JointAction zero{};
  std::vector<float> obs_a(a.mlp_obs_dim()), obs_b(b.mlp_obs_dim()), obs_own(a.mlp_obs_dim());
  std::vector<float> att_own(a.attention_obs_dim()), att_b(b.attention_obs_dim());
  PerceptionTracker own_tracker(PerceptionTrackerOf(tracked));  // what evaluation runs for such a policy
  PerceptionTracker pass_through(TrackerSettings{});
  double raw_error = 0, tracked_error = 0;
  int steps = 0;
  for (int episode = 0; episode < 3; ++episode) {
    a.Reset();
    b.Reset();
    for (int t = 0; !a.done(); ++t, ++steps) {
      ASSERT_FALSE(b.done()) << "episode " << episode << " step " << t;
      a.MlpObs(0, obs_a);
      b.MlpObs(0, obs_b);
      // The first step has nothing to filter: the views agree; later they must not.
      if (t == 0) {
        EXPECT_EQ(obs_a, obs_b);
      }
      // A tracker outside a world without one gives the policy the tracked env's views.
      for (int r = 0; r < kNumRobots; ++r) {
        own_tracker.PolicyObs(a, r, /*attention=*/false, obs_own);
        b.MlpObs(r, obs_b);
        ASSERT_EQ(obs_own, obs_b) << "robot " << r << " step " << t;
        own_tracker.PolicyObs(a, r, /*attention=*/true, att_own);
        b.AttentionObs(r, att_b);
        ASSERT_EQ(att_own, att_b) << "robot " << r << " step " << t;
        // Gain 1 is no tracker: the untracked env's own view.
        pass_through.PolicyObs(a, r, /*attention=*/false, obs_own);
        a.MlpObs(r, obs_a);
        ASSERT_EQ(obs_own, obs_a) << "robot " << r << " step " << t;
      }
      for (size_t j = 0; j < a.perception(1).humans.size(); ++j) {
        raw_error += Norm(a.perception(1).humans[j].position - a.state().humans[j].position);
        tracked_error += Norm(b.perception(1).humans[j].position - b.state().humans[j].position);
      }
      a.Step(zero);
      b.Step(zero);
      ASSERT_EQ(a.state().robots[0].position.x, b.state().robots[0].position.x) << "step " << t;
      ASSERT_EQ(a.state().robots[2].position.y, b.state().robots[2].position.y) << "step " << t;
    }
    EXPECT_TRUE(b.done());
  }
  EXPECT_GT(steps, 30);
  EXPECT_LT(tracked_error, 0.8 * raw_error);
  // ...and the views differ once the tracker runs.
  a.Reset();
  b.Reset();
  a.Step(zero);
  b.Step(zero);
  a.MlpObs(1, obs_a);
  b.MlpObs(1, obs_b);
  EXPECT_NE(obs_a, obs_b);
  ExpectRefused({"circle_crossing(perception_filter=0)",
                 "circle_crossing(perception_filter=0.2,residual_filter=0.5)",
                 "circle_crossing(perception_filter=1.5)", "circle_crossing(perception_filter=nan)"},
                "perception_filter");
}

// A tracked policy's evaluation runs its tracker and controller itself, in a world without
// them: the policy's views and the team's motion are those of the tracked training world
// (residual_scale=0.5, perception_filter=0.2 and `tracking`, a zero residual).
void ExpectEvaluationTracksAsTraining(const std::string& tracking, bool along_heading,
                                      uint64_t seed) {
  const WorldModel plain = MakeModel("circle_crossing(humans=5)");
  Env untracked(plain, seed);
  Env tracked(MakeModel("circle_crossing(humans=5,residual_scale=0.5,perception_filter=0.2," +
                        tracking + ")"),
              seed);
  // What evaluation builds from the training world, as eval_checkpoint.cc does.
  PerceptionTracker tracker(PerceptionTrackerOf(tracked.model()));
  ResidualController controller(plain, ControllerTrackerOf(tracked.model()));
  ASSERT_EQ(ControllerTrackerOf(tracked.model()).gain, 0.2);
  ASSERT_EQ(PerceptionTrackerOf(tracked.model()).self_along_heading, along_heading);
  std::vector<float> own(untracked.attention_obs_dim()), trained(tracked.attention_obs_dim());
  const JointAction zero{};
  for (int t = 0; !tracked.done(); ++t) {
    ASSERT_FALSE(untracked.done()) << "step " << t;
    for (int r = 0; r < kNumRobots; ++r) {
      tracker.PolicyObs(untracked, r, /*attention=*/true, own);
      tracked.AttentionObs(r, trained);
      ASSERT_EQ(own, trained) << "robot " << r << " step " << t;
    }
    untracked.Step(controller.Executed(untracked, zero, 0.5));
    tracked.Step(zero);
    for (int r = 0; r < kNumRobots; ++r) {
      ASSERT_EQ(untracked.state().robots[r].position, tracked.state().robots[r].position)
          << "robot " << r << " step " << t;
    }
  }
}

// The world moves every agent by its new velocity, which is what is perceived after the
// step. Predicting by it, a tracker without measurement noise stays on the truth exactly;
// predicting by the velocity of a step earlier, it falls behind as soon as an agent turns.
TEST(TrackerPrediction, TheMeasuredVelocityDoesNotLagAndEvaluationTracksAsTrainingDid) {
  const std::string noiseless = "circle_crossing(humans=5,obs_noise=0,residual_scale=0.5,"
                                "perception_filter=0.2,tracker_prediction=";
  Env measured(MakeModel(noiseless + "measured_velocity)"), 71);
  Env last(MakeModel(noiseless + "last_velocity)"), 71);
  const JointAction zero{};  // the controller drives: robots and pedestrians turn
  double lag = 0.0;
  int steps = 0;
  for (; !measured.done() && !last.done(); ++steps) {
    for (int r = 0; r < kNumRobots; ++r) {
      for (int i = 0; i < kNumRobots; ++i) {
        ASSERT_EQ(measured.perception(r).robots[i].position, measured.state().robots[i].position)
            << "step " << steps;
      }
      for (size_t j = 0; j < measured.state().humans.size(); ++j) {
        ASSERT_EQ(measured.perception(r).humans[j].position, measured.state().humans[j].position)
            << "step " << steps;
        lag += Norm(last.perception(r).humans[j].position - last.state().humans[j].position);
      }
    }
    measured.Step(zero);
    last.Step(zero);
  }
  EXPECT_GT(steps, 20);
  EXPECT_GT(lag, 0.01);
  // Evaluation runs the same tracker outside a world without one.
  ExpectEvaluationTracksAsTraining("tracker_prediction=measured_velocity", /*along=*/false, 72);
  ExpectRefused({"circle_crossing(tracker_prediction=next_velocity)",
                 "circle_crossing(tracker_prediction=)",
                 // nothing to predict for: no tracker runs
                 "circle_crossing(tracker_prediction=measured_velocity)",
                 "circle_crossing(residual_filter=0.2,tracker_prediction=measured_velocity)"},
                "tracker_prediction");
}

// A robot that takes its own velocity along its heading (tracker_self_along_heading) projects
// only its own measured velocity, and exactly so; its partners and the pedestrians are
// tracked as before. The same world and actions without the field give the measurements.
TEST(TrackerSelfAlongHeading, ProjectsOnlyTheRobotsOwnVelocityOntoItsHeading) {
  const std::string tracked = "circle_crossing(humans=5,perception_filter=0.2,"
                              "tracker_prediction=measured_velocity";
  Env along(MakeModel(tracked + ",tracker_self_along_heading=true)"), 81);
  Env as_measured(MakeModel(tracked + ")"), 81);
  JointAction turning{};
  for (int i = 0; i < kNumRobots; ++i) {
    turning[i * kActionDim] = 0.6;       // forward
    turning[i * kActionDim + 1] = 0.4;   // and turning, so old and new headings differ
  }
  double across = 0.0;  // the measured velocity's component across the heading, summed
  int steps = 0;
  for (; !along.done(); ++steps) {
    ASSERT_FALSE(as_measured.done());
    for (int r = 0; r < kNumRobots; ++r) {
      const Agent& self = along.perception(r).robots[r];
      const Agent& measured_self = as_measured.perception(r).robots[r];
      if (steps == 0) {  // the tracker starts from the measurement
        ASSERT_EQ(self.velocity, measured_self.velocity) << "robot " << r;
        continue;
      }
      ASSERT_EQ(self.velocity, AlongHeading(measured_self.velocity, measured_self.heading))
          << "robot " << r << " step " << steps;
      const Vec2 left{-std::sin(self.heading), std::cos(self.heading)};
      EXPECT_NEAR(Dot(self.velocity, left), 0.0, 1e-12);
      across += std::abs(Dot(measured_self.velocity, left));
      for (int j = 0; j < kNumRobots; ++j) {
        if (j == r) continue;
        ASSERT_EQ(along.perception(r).robots[j].velocity,
                  as_measured.perception(r).robots[j].velocity);
      }
      for (size_t j = 0; j < along.perception(r).humans.size(); ++j) {
        ASSERT_EQ(along.perception(r).humans[j].position,
                  as_measured.perception(r).humans[j].position);
      }
    }
    along.Step(turning);
    as_measured.Step(turning);
    ASSERT_EQ(along.state().robots[0].position, as_measured.state().robots[0].position);
  }
  EXPECT_GT(steps, 20);
  EXPECT_GT(across, 0.1 * steps);  // there was something to project away
  // Evaluation's own tracker and controller, outside a tracked world, do the same.
  ExpectEvaluationTracksAsTraining(
      "tracker_prediction=measured_velocity,tracker_self_along_heading=true", /*along=*/true, 82);
  ExpectRefused({"circle_crossing(tracker_self_along_heading=maybe)",
                 // no tracker to take it
                 "circle_crossing(tracker_self_along_heading=true)",
                 // a holonomic robot does not move along its heading
                 "circle_crossing(kinematics=holonomic,perception_filter=0.2,"
                 "tracker_self_along_heading=true)"},
                "tracker_self_along_heading");
}

// The same action for every robot.
JointAction EveryRobot(const std::array<double, kActionDim>& a) {
  JointAction joint{};
  for (int i = 0; i < kNumRobots; ++i) {
    for (int k = 0; k < kActionDim; ++k) joint[i * kActionDim + k] = a[k];
  }
  return joint;
}

TEST(ResidualMode, APreferredVelocityShiftGoesThroughTheControllersSolve) {
  const WorldModel plain_model = MakeModel("circle_crossing(humans=5,obs_noise=0)");
  const WorldModel preferred_model = MakeModel(
      "circle_crossing(humans=5,obs_noise=0,residual_scale=0.5,residual_mode=preferred)");
  FormationBaseline baseline(plain_model);
  // A zero correction is the controller itself.
  for (uint64_t seed : {51u, 52u}) {
    Env residual(preferred_model, seed), plain(plain_model, seed);
    EXPECT_TRUE(StepBoth(residual, plain, baseline, {0.0, 0.0}, 0.5).empty()) << seed;
  }
  // A correction moves each robot's preferred velocity (along its heading, to its left, in
  // units of scale·v_max) and the controller solves for it: not an addition to its action.
  ResidualController controller(preferred_model, TrackerSettings{});
  // Each its own: a solver's result depends on the calls before it (its agent tree).
  FormationBaseline reference(plain_model), additive(plain_model);
  Env env(plain_model, 53);
  const std::array<double, kActionDim> a = {0.6, -0.4};
  const JointAction residual = EveryRobot(a);
  int differs_from_additive = 0;
  for (int t = 0; t < 12 && !env.done(); ++t) {
    const JointAction executed = controller.Executed(env, residual, 0.5);
    for (int i = 0; i < kNumRobots; ++i) {
      const Agent& self = env.state().robots[i];
      const Vec2 along{std::cos(self.heading), std::sin(self.heading)};
      const Vec2 left{-along.y, along.x};
      const Vec2 shift = (along * a[0] + left * a[1]) * (0.5 * plain_model.v_max);
      ControllerAdjustment adjustment;
      adjustment.preferred_shift = shift;
      const std::array<double, kActionDim> want = reference.ActFor(env.state(), i, adjustment);
      const std::array<double, kActionDim> base = additive.ActFor(env.state(), i);
      // Near, not equal: with -march=native the compiler may fuse this file's shift
      // arithmetic into FMAs differently from baseline.cc's.
      EXPECT_NEAR(executed[i * kActionDim], want[0], 1e-9) << "step " << t << " robot " << i;
      EXPECT_NEAR(executed[i * kActionDim + 1], want[1], 1e-9) << "step " << t << " robot " << i;
      differs_from_additive +=
          std::abs(executed[i * kActionDim] - std::clamp(base[0] + 0.5 * a[0], -1.0, 1.0)) > 1e-3;
    }
    env.Step(executed);
  }
  EXPECT_GT(differs_from_additive, 0);
  // A non-finite correction reaches the world unchanged, which ends the episode on it.
  Env fresh(plain_model, 54);
  JointAction bad{};
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  const JointAction executed = ResidualController(preferred_model, TrackerSettings{}).Executed(fresh, bad, 0.5);
  EXPECT_TRUE(std::isnan(executed[2]));
  EXPECT_TRUE(std::isfinite(executed[0]));
  ExpectRefused({"circle_crossing(residual_mode=preferred)", "circle_crossing(residual_mode=parameters)",
                 "circle_crossing(residual_scale=1,residual_mode=parameters)",
                 "circle_crossing(residual_scale=0.5,residual_mode=other)"},
                "residual_mode");
}

TEST(ResidualMode, ParametersScaleThePreferredVelocityAndThePedestrianMarginOfTheSolve) {
  const WorldModel plain_model = MakeModel("circle_crossing(humans=5,obs_noise=0)");
  const WorldModel parameters_model = MakeModel(
      "circle_crossing(humans=5,obs_noise=0,residual_scale=0.5,residual_mode=parameters)");
  FormationBaseline baseline(plain_model);
  Env zero(parameters_model, 61), plain(plain_model, 61);
  EXPECT_TRUE(StepBoth(zero, plain, baseline, {0.0, 0.0}, 0.5).empty());
  // Solved with preferred velocity × (1 + s·a0) and margin × (1 + s·a1); a margin that is
  // ignored would equal the solve with the speed factor alone.
  ResidualController controller(parameters_model, TrackerSettings{});
  FormationBaseline reference(plain_model), speed_only(plain_model);
  Env env(plain_model, 62);
  const std::array<double, kActionDim> a = {-0.4, -0.8};
  const JointAction residual = EveryRobot(a);
  int margin_mattered = 0;
  for (int t = 0; t < 40 && !env.done(); ++t) {
    const JointAction executed = controller.Executed(env, residual, 0.5);
    for (int i = 0; i < kNumRobots; ++i) {
      ControllerAdjustment adjustment;
      adjustment.preferred_gain = 1.0 + 0.5 * a[0];
      adjustment.human_margin_gain = 1.0 + 0.5 * a[1];
      const std::array<double, kActionDim> want = reference.ActFor(env.state(), i, adjustment);
      adjustment.human_margin_gain = 1.0;
      const std::array<double, kActionDim> speed = speed_only.ActFor(env.state(), i, adjustment);
      for (int k = 0; k < kActionDim; ++k) {
        EXPECT_NEAR(executed[i * kActionDim + k], want[k], 1e-9)  // as above
            << "step " << t << " robot " << i;
        margin_mattered += std::abs(executed[i * kActionDim + k] - speed[k]) > 1e-3;
      }
    }
    env.Step(executed);
  }
  EXPECT_GT(margin_mattered, 0);
}

// The scenario's controller_* fields choose the controller under the residual, in training
// (Env) and wherever ControllerParams is read; the paper's baseline is the default.
TEST(ResidualMode, TheScenarioChoosesTheControllerUnderTheResidual) {
  const WorldModel plain_model = MakeModel("circle_crossing(humans=5,obs_noise=0)");
  const WorldModel model =
      MakeModel("circle_crossing(humans=5,obs_noise=0,residual_scale=0.5,"
                "controller_full_avoidance=true,controller_human_margin=0.2)");
  const BaselineParams controller = ControllerParams(model);
  EXPECT_TRUE(controller.full_avoidance_of_humans);
  EXPECT_EQ(controller.human_margin, 0.2);
  EXPECT_FALSE(ControllerParams(plain_model).full_avoidance_of_humans);
  EXPECT_EQ(ControllerParams(plain_model).human_margin, BaselineParams{}.human_margin);
  int diverged_from_paper = 0;
  for (uint64_t seed : {81u, 82u, 83u}) {
    FormationBaseline chosen(plain_model, controller), paper(plain_model);
    Env residual(model, seed), plain(plain_model, seed);
    EXPECT_TRUE(StepBoth(residual, plain, chosen, {0.0, 0.0}, 0.5).empty()) << seed;
    Env residual_again(model, seed), plain_again(plain_model, seed);
    diverged_from_paper += !StepBoth(residual_again, plain_again, paper, {0.0, 0.0}, 0.5).empty();
  }
  EXPECT_GT(diverged_from_paper, 0);
  // Each field on its own changes the solve.
  for (const char* one : {"controller_full_avoidance=true", "controller_human_margin=0.2"}) {
    const WorldModel m =
        MakeModel(std::string("circle_crossing(humans=5,obs_noise=0,residual_scale=0.5,") + one +
                  ")");
    FormationBaseline paper(plain_model);
    Env residual(m, 84), plain(plain_model, 84);
    EXPECT_FALSE(StepBoth(residual, plain, paper, {0.0, 0.0}, 0.5).empty()) << one;
  }
  ExpectRefused({"circle_crossing(controller_full_avoidance=true)",
                 "circle_crossing(controller_human_margin=0.2)",
                 "circle_crossing(residual_scale=0.5,controller_human_margin=-0.1)",
                 "circle_crossing(residual_scale=0.5,controller_human_margin=1.5)",
                 "circle_crossing(residual_scale=0.5,controller_full_avoidance=maybe)"},
                "controller_");
}

TEST(ResidualMode, ScaleOutsideItsRangeIsRefused) {
  ExpectRefused({"circle_crossing(residual_scale=-0.1)", "circle_crossing(residual_scale=2.5)",
                 "circle_crossing(residual_scale=nan)",
                 "circle_crossing(residual_scale=0.5,residual_filter=0)",
                 "circle_crossing(residual_scale=0.5,residual_filter=1.5)"},
                "residual_");
}

}  // namespace
}  // namespace cemrrl::sim
