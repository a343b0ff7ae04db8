// Scripted ORCA formation baseline: preferred velocities from a leader-follower law, made
// collision-free by one ORCA solve over robots + pedestrians, then mapped to commands.
#include "cemrrl/sim/baseline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "cemrrl/base/check.h"
#include "cemrrl/sim/scenario.h"

namespace cemrrl::sim {
namespace {

double WrapPi(double a) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  a = std::fmod(a + std::numbers::pi, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a - std::numbers::pi;
}

double Clamp1(double x) { return std::clamp(x, -1.0, 1.0); }

// The pedestrians' preferred-velocity rule (docs/behaviour.md §1) with a speed: toward
// `target` at `speed`, or exactly the remaining displacement (per second) when closer than
// that.
Vec2 Toward(Vec2 from, Vec2 target, double speed) {
  const Vec2 d = target - from;
  const double n = Norm(d);
  return n <= speed ? d : d * (speed / n);
}

// Smallest t ≥ 0 with |p + w t| = r (p relative position, w relative velocity); 0 when
// already overlapping, ∞ when never.
double TimeToCollision(Vec2 p, Vec2 w, double r) {
  const double c = AbsSq(p) - r * r;
  if (c <= 0.0) return 0.0;
  const double a = AbsSq(w), b = Dot(p, w);
  const double disc = b * b - a * c;
  if (b >= 0.0 || disc <= 0.0) return std::numeric_limits<double>::infinity();
  return (-b - std::sqrt(disc)) / a;
}

}  // namespace

std::array<double, kActionDim> VelocityToAction(const WorldModel& model, const Agent& robot,
                                                Vec2 u, double reverse_speed) {
  if (model.kinematics == Kinematics::kHolonomic) {
    // ActionToCommand is ClipNorm(a·gain·v_max, v_max); |u| ≤ v_max inverts it exactly.
    const Vec2 a = ClipNorm(u, model.v_max) / (model.holonomic_gain * model.v_max);
    return {Clamp1(a.x), Clamp1(a.y)};
  }
  if (AbsSq(u) < 1e-12) return {0.0, 0.0};
  // Turn toward u (or, for a slow u pointing behind, toward −u and back up: a differential
  // drive need not turn around for a small correction); drive the part of u along the heading held during this step.
  double err = WrapPi(std::atan2(u.y, u.x) - robot.heading);
  if (std::abs(err) > 0.5 * std::numbers::pi && Norm(u) < reverse_speed * model.v_max) {
    err = WrapPi(err + std::numbers::pi);
  }
  const double w = std::clamp(err / model.time_step, -model.w_max, model.w_max);
  const double v = Dot(u, Vec2{std::cos(robot.heading), std::sin(robot.heading)});
  return {Clamp1(v / model.v_max), Clamp1(w / model.w_max)};
}

FormationBaseline::FormationBaseline(const WorldModel& model, BaselineParams params)
    : model_(model), params_(params), solver_([&] {
        OrcaParams p = params.orca;
        p.time_step = model.time_step;
        return p;
      }()) {
  CEMRRL_CHECK(params_.slot_time > 0.0 && params_.leader_speed > 0.0);
  CEMRRL_CHECK(params_.human_margin >= 0.0);
}

Vec2 FormationBaseline::LeaderPreferred(const WorldState& state) const {
  const double worst = std::max(FormationError(state, 1), FormationError(state, 2));
  const double excess = std::max(0.0, worst - params_.slow_error);
  const double cruise = std::min(params_.leader_speed, model_.v_max);
  const double speed =
      std::max(params_.min_leader_speed * cruise, cruise / (1.0 + params_.slow_gain * excess));
  const Agent& leader = state.robots[0];
  return Toward(leader.position, leader.goal, speed);
}

Vec2 FormationBaseline::FollowerPreferred(const WorldState& state, int follower) const {
  // Feed-forward the leader's velocity, feed back the slot error p⁰ + f^i − p^i: the slot
  // is reached in slot_time if the leader keeps its velocity (a look-ahead target).
  const Agent& leader = state.robots[0];
  const Vec2 slot = leader.position + state.formation_world[follower - 1];
  const Vec2 u = leader.velocity + (slot - state.robots[follower].position) / params_.slot_time;
  return ClipNorm(u, model_.v_max);
}

std::array<Vec2, kNumRobots> FormationBaseline::DesiredVelocities(
    const WorldState& state, int adjusted, const ControllerAdjustment& adjustment) {
  const size_t n = kNumRobots + state.humans.size();
  agents_.resize(n);
  velocities_.resize(n);
  for (int i = 0; i < kNumRobots; ++i) {
    const Agent& r = state.robots[i];
    OrcaAgent& a = agents_[i];
    a.position = r.position;
    a.velocity = r.velocity;
    a.pref_velocity = i == 0 ? LeaderPreferred(state) : FollowerPreferred(state, i);
    // Only when it changes something: ClipNorm of an already clipped velocity may move its
    // last bits, and an unadjusted solve must be the baseline's own.
    if (i == adjusted &&
        (adjustment.preferred_gain != 1.0 || AbsSq(adjustment.preferred_shift) > 0.0)) {
      a.pref_velocity = ClipNorm(
          a.pref_velocity * adjustment.preferred_gain + adjustment.preferred_shift, model_.v_max);
    }
    a.radius = r.radius + params_.robot_margin;
    a.max_speed = model_.v_max;
  }
  // Pedestrians are predicted to keep their velocity (their own solve is discarded).
  const double margin =
      params_.human_margin * (adjusted >= 0 ? adjustment.human_margin_gain : 1.0);
  for (size_t j = 0; j < state.humans.size(); ++j) {
    const Agent& h = state.humans[j];
    OrcaAgent& a = agents_[kNumRobots + j];
    a.position = h.position;
    a.velocity = h.velocity;
    a.pref_velocity = h.velocity;
    a.radius = h.radius + margin;
    a.max_speed = h.v_pref;
    a.reciprocates = !params_.full_avoidance_of_humans;
  }
  solver_.ComputeVelocities(agents_, velocities_);
  return {velocities_[0], velocities_[1], velocities_[2]};
}

double FormationBaseline::SafeForwardAction(const WorldState& state, int robot,
                                            double a0) const {
  // This step a unicycle moves along its current heading only, so ORCA's guarantee does
  // not carry over to the executed motion. Keep a0 if its time to collision is at least
  // safety_ttc; else the safe forward action a = 0.1·k (k = −10..10) closest to a0; if
  // none is safe, the one that collides latest.
  const Agent& self = state.robots[robot];
  const Vec2 heading = Vec2{std::cos(self.heading), std::sin(self.heading)} * model_.v_max;
  if (MinTimeToCollision(state, robot, heading * a0) >= params_.safety_ttc) return a0;
  double best_a = 0.0, best_dist = std::numeric_limits<double>::infinity();
  double latest_a = 0.0, latest_ttc = -1.0;
  for (int k = -10; k <= 10; ++k) {
    const double a = 0.1 * k;
    const double ttc = MinTimeToCollision(state, robot, heading * a);
    if (ttc >= params_.safety_ttc && std::abs(a - a0) < best_dist) {
      best_dist = std::abs(a - a0);
      best_a = a;
    }
    if (ttc > latest_ttc) {
      latest_ttc = ttc;
      latest_a = a;
    }
  }
  return std::isfinite(best_dist) ? best_a : latest_a;
}

double FormationBaseline::MinTimeToCollision(const WorldState& state, int robot,
                                             Vec2 velocity) const {
  const Agent& self = state.robots[robot];
  double ttc = std::numeric_limits<double>::infinity();
  const auto check = [&](const Agent& other, double margin) {
    ttc = std::min(ttc, TimeToCollision(other.position - self.position,
                                        other.velocity - velocity,
                                        self.radius + other.radius + margin));
  };
  for (const Agent& h : state.humans) check(h, params_.safety_margin);
  for (int j = 0; j < kNumRobots; ++j) {
    if (j != robot) check(state.robots[j], 0.0);
  }
  return ttc;
}

std::array<double, kActionDim> FormationBaseline::RobotAction(const WorldState& state, int robot,
                                                              Vec2 u) const {
  std::array<double, kActionDim> a =
      VelocityToAction(model_, state.robots[robot], u, params_.reverse_speed);
  if (model_.kinematics == Kinematics::kUnicycle && params_.safety_ttc > 0.0) {
    a[0] = SafeForwardAction(state, robot, a[0]);
  }
  return a;
}

JointAction FormationBaseline::Act(const Env& env) {
  CEMRRL_CHECK(!env.done());
  const WorldState& state = env.state();
  const std::array<Vec2, kNumRobots> u = DesiredVelocities(state);
  JointAction action{};
  for (int i = 0; i < kNumRobots; ++i) {
    const std::array<double, kActionDim> a = RobotAction(state, i, u[i]);
    action[i * kActionDim] = a[0];
    action[i * kActionDim + 1] = a[1];
  }
  return action;
}

std::array<double, kActionDim> FormationBaseline::ActFor(const WorldState& state, int robot,
                                                         const ControllerAdjustment& adjustment) {
  CEMRRL_CHECK(robot >= 0 && robot < kNumRobots);
  return RobotAction(state, robot, DesiredVelocities(state, robot, adjustment)[robot]);
}

BaselineParams ControllerParams(const WorldModel& trained) {
  return ControllerParams(trained.controller_full_avoidance, trained.controller_human_margin);
}

BaselineParams ControllerParams(bool full_avoidance_of_humans, double human_margin) {
  BaselineParams p;
  p.full_avoidance_of_humans = full_avoidance_of_humans;
  p.human_margin = human_margin;
  return p;
}

bool ChangesTheController(const BaselineParams& controller) {
  const BaselineParams paper;
  return controller.full_avoidance_of_humans != paper.full_avoidance_of_humans ||
         controller.human_margin != paper.human_margin;
}

ResidualController::ResidualController(const WorldModel& model, const TrackerSettings& tracker,
                                       const BaselineParams& controller)
    : baseline_(model, controller), tracker_(tracker),
      mode_(model.residual_mode), v_max_(model.v_max) {}

void ResidualController::Track(const Env& env) {
  // Noisy positions and velocities of everyone (itself included); headings, goals and
  // formation slots are known exactly, as in the robot's observation.
  const std::array<Perception, kNumRobots>& p = tracker_.Track(env);
  for (int i = 0; i < kNumRobots; ++i) {
    WorldState& e = estimate_[i];
    e.formation_world = env.state().formation_world;
    e.robots = p[i].robots;
    e.humans.assign(p[i].humans.begin(), p[i].humans.end());
  }
}

ControllerAdjustment ResidualController::Adjustment(int robot, double a0, double a1,
                                                    double scale) const {
  ControllerAdjustment adjustment;
  if (mode_ == ResidualMode::kPreferred) {
    // Along the heading and to its left: the frame the policy's action lives in.
    const double heading = estimate_[robot].robots[robot].heading;
    const Vec2 along{std::cos(heading), std::sin(heading)};
    const Vec2 left{-along.y, along.x};
    adjustment.preferred_shift = (along * a0 + left * a1) * (scale * v_max_);
  } else if (mode_ == ResidualMode::kParameters) {
    adjustment.preferred_gain = 1.0 + scale * std::clamp(a0, -1.0, 1.0);
    adjustment.human_margin_gain = 1.0 + scale * std::clamp(a1, -1.0, 1.0);
  }
  return adjustment;
}

JointAction ResidualController::Executed(const Env& env, const JointAction& residual,
                                         double scale) {
  CEMRRL_CHECK(!env.done());
  Track(env);
  JointAction executed{};
  for (int i = 0; i < kNumRobots; ++i) {
    const double a0 = residual[i * kActionDim], a1 = residual[i * kActionDim + 1];
    if (mode_ != ResidualMode::kAction) {
      // A non-finite action passes through unchanged, as in action mode below.
      const std::array<double, kActionDim> a =
          std::isfinite(a0) && std::isfinite(a1)
              ? baseline_.ActFor(estimate_[i], i, Adjustment(i, a0, a1, scale))
              : std::array<double, kActionDim>{a0, a1};
      std::copy(a.begin(), a.end(), executed.begin() + i * kActionDim);
      continue;
    }
    const std::array<double, kActionDim> base = baseline_.ActFor(estimate_[i], i);
    for (int k = 0; k < kActionDim; ++k) {
      const double a = residual[i * kActionDim + k];
      executed[i * kActionDim + k] =
          std::isfinite(a) ? std::clamp(base[k] + scale * a, -1.0, 1.0) : a;
    }
  }
  return executed;
}

Result<std::vector<EvalRow>> EvaluateBaseline(const std::vector<int>& humans_list, int episodes,
                                              uint64_t seed, const std::string& profile,
                                              const BaselineParams& params) {
  std::vector<EvalRow> rows;
  for (int humans : humans_list) {
    const std::string spec = "circle_crossing(humans=" + std::to_string(humans) +
                             ",profile=" + profile + ")";
    CEMRRL_ASSIGN_OR_RETURN(const WorldModel model, MakeScenario(spec));
    FormationBaseline baseline(model, params);
    const uint64_t scenario_seed = seed + static_cast<uint64_t>(humans) * kEvalSeedsPerScenario;
    const std::vector<EpisodeMetrics> metrics = RunEpisodes(
        model, episodes, scenario_seed, [&](const Env& env) { return baseline.Act(env); });
    rows.push_back(Summarize("ORCA-formation", humans, metrics));
  }
  return rows;
}

}  // namespace cemrrl::sim
