// StepWorld in the order of docs/behaviour.md §2: pedestrian ORCA velocities, robot
// commands (with noise), swept separations, simultaneous Euler move, goal test, termination,
// rewards.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "cemrrl/base/check.h"
#include "cemrrl/sim/rewards.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::sim {
namespace {

// d_min when a robot has no counted neighbour at all (e.g. no pedestrians, reference).
constexpr double kNoNeighbour = 1e9;
// Scenario times are multiples of Δt; tolerate the accumulated rounding of t += Δt.
constexpr double kTimeEps = 1e-9;

// Per-thread scratch for the ORCA call, so a step allocates nothing in steady state.
struct Scratch {
  std::vector<OrcaAgent> agents;
  std::vector<Vec2> velocities;
};
thread_local Scratch scratch;

double Clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

double WrapAngle(double a) {
  return std::remainder(a, 2.0 * std::numbers::pi);  // into [−π, π]
}

// docs/behaviour.md §1: preferred velocity = (g − p) if ‖g − p‖ ≤ 1 else the unit vector
// toward g.
Vec2 PreferredVelocity(const Agent& h) {
  const Vec2 d = h.goal - h.position;
  const double n = Norm(d);
  return n <= 1.0 ? d : d / n;
}

// Sudden stop / reversal switches, evaluated at the start of the step (time t).
void ApplyBehaviours(const WorldModel& m, WorldState* s) {
  const int n = static_cast<int>(s->humans.size());
  if (m.stop_ped >= 0 && m.stop_ped < n && s->time + kTimeEps >= m.stop_at) {
    s->human_stopped[m.stop_ped] = true;
  }
  if (m.reverse_ped >= 0 && m.reverse_ped < n && s->time + kTimeEps >= m.reverse_at) {
    Agent& h = s->humans[m.reverse_ped];
    h.goal = h.start;
  }
}

// (1) ORCA among pedestrians only: robots are invisible to them. A stopped pedestrian is
// still an obstacle (zero velocity) but does not move.
void PedestrianVelocities(const WorldState& s, OrcaSolver* orca, std::span<Vec2> out) {
  const size_t n = s.humans.size();
  scratch.agents.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const Agent& h = s.humans[j];
    OrcaAgent& a = scratch.agents[j];
    a.position = h.position;
    a.velocity = s.human_stopped[j] ? Vec2{} : h.velocity;
    a.pref_velocity = s.human_stopped[j] ? Vec2{} : PreferredVelocity(h);
    a.radius = h.radius;
    a.max_speed = h.v_pref;
  }
  if (n > 0) orca->ComputeVelocities(scratch.agents, out);
  for (size_t j = 0; j < n; ++j) {
    if (s.human_stopped[j]) out[j] = Vec2{};
  }
}

// (2) Executed robot velocity (world frame) and heading after the step. Unicycle uses ψ
// before its update: p += Δt·v·(cos ψ, sin ψ), then ψ += Δt·w.
void RobotCommand(const WorldModel& m, const Agent& r, double a0, double a1, Rng& rng,
                  Vec2* velocity, double* heading) {
  Vec2 cmd = ActionToCommand(m, Clamp(a0, -1.0, 1.0), Clamp(a1, -1.0, 1.0));
  const double sigma = m.action_noise;
  if (sigma > 0.0) cmd += Vec2{rng.Normal(0.0, sigma), rng.Normal(0.0, sigma)};
  if (m.kinematics == Kinematics::kUnicycle) {
    const double v = Clamp(cmd.x, -m.v_max, m.v_max);
    const double w = Clamp(cmd.y, -m.w_max, m.w_max);
    *velocity = Vec2{v * std::cos(r.heading), v * std::sin(r.heading)};
    *heading = WrapAngle(r.heading + m.time_step * w);
  } else {
    *velocity = ClipNorm(cmd, m.v_max);
    // Holonomic robots face their velocity when moving (ours; the heading is cosmetic).
    *heading = AbsSq(*velocity) > 1e-18 ? std::atan2(velocity->y, velocity->x) : r.heading;
  }
}

struct Separation {
  std::array<double, kNumRobots> spec{};    // d_min of docs/behaviour.md §2 (profile's pair set)
  std::array<double, kNumRobots> reward{};  // as spec, plus robot–robot collisions
  bool collision = false;
  uint8_t hit_pedestrian = 0, hit_robot = 0;  // bit i = robot i
};

// (3) Swept separation d = min centre distance over the step − r_a − r_b for every
// robot–pedestrian and robot–robot pair (constant velocities over Δt).
Separation Separations(const WorldModel& m, const WorldState& s,
                       const std::array<Vec2, kNumRobots>& rv, std::span<const Vec2> hv) {
  Separation out;
  const double dt = m.time_step;
  for (int i = 0; i < kNumRobots; ++i) {
    const Agent& r = s.robots[i];
    double d_ped = kNoNeighbour, d_rob = kNoNeighbour;
    for (size_t j = 0; j < s.humans.size(); ++j) {
      const Agent& h = s.humans[j];
      const double d = MinDistanceOverStep(r.position - h.position, (rv[i] - hv[j]) * dt) -
                       r.radius - h.radius;
      d_ped = std::min(d_ped, d);
    }
    for (int k = 0; k < kNumRobots; ++k) {
      if (k == i) continue;
      const Agent& o = s.robots[k];
      const double d = MinDistanceOverStep(r.position - o.position, (rv[i] - rv[k]) * dt) -
                       r.radius - o.radius;
      d_rob = std::min(d_rob, d);
    }
    out.spec[i] = m.dmin_counts_robots ? std::min(d_ped, d_rob) : d_ped;
    // A robot–robot collision ends the episode in both profiles, so it also earns the
    // collision reward even where d_min ignores robots (reference).
    out.reward[i] = d_rob < 0.0 ? std::min(out.spec[i], d_rob) : out.spec[i];
    out.collision = out.collision || d_ped < 0.0 || d_rob < 0.0;
    if (d_ped < 0.0) out.hit_pedestrian |= static_cast<uint8_t>(1u << i);
    if (d_rob < 0.0) out.hit_robot |= static_cast<uint8_t>(1u << i);
  }
  return out;
}

void MoveHumans(double dt, std::span<const Vec2> hv, WorldState* s) {
  for (size_t j = 0; j < s->humans.size(); ++j) {
    Agent& h = s->humans[j];
    h.position += hv[j] * dt;
    h.velocity = hv[j];
    if (AbsSq(hv[j]) > 1e-18) h.heading = std::atan2(hv[j].y, hv[j].x);
  }
}

// (4) Simultaneous Euler move of every agent; t += Δt.
void Move(const WorldModel& m, const std::array<Vec2, kNumRobots>& rv,
          const std::array<double, kNumRobots>& heading, std::span<const Vec2> hv,
          WorldState* s) {
  const double dt = m.time_step;
  for (int i = 0; i < kNumRobots; ++i) {
    s->robots[i].position += rv[i] * dt;
    s->robots[i].velocity = rv[i];
    s->robots[i].heading = heading[i];
  }
  MoveHumans(dt, hv, s);
  s->step += 1;
  s->time += dt;
}

bool AllFinite(const JointAction& action, const std::array<Vec2, kNumRobots>& rv,
               std::span<const Vec2> hv) {
  for (double a : action) {
    if (!std::isfinite(a)) return false;
  }
  for (const Vec2& v : rv) {
    if (!IsFinite(v)) return false;
  }
  for (const Vec2& v : hv) {
    if (!IsFinite(v)) return false;
  }
  return true;
}

// Numerical trouble: nothing moves, the episode ends as truncated (MuJoCo-style: count it
// and carry on rather than crash).
void EndOnNumericalTrouble(const WorldModel& m, WorldState* s, StepResult* res) {
  s->step += 1;
  s->time += m.time_step;
  s->outcome = Outcome::kTimeout;
  res->numerical_error = true;
  res->truncated = true;
  res->outcome = Outcome::kTimeout;
}

// (7) Rewards. Reference followers use the pre-move formation error.
void Rewards(const WorldModel& m, const Separation& sep, bool reached, double dist_before,
             double dist_after, const std::array<double, 2>& e_before, StepResult* res) {
  res->rewards[0] = LeaderReward(m, sep.reward[0], reached, dist_before, dist_after);
  for (int f = 0; f < 2; ++f) {
    const double e = m.profile == Profile::kReference ? e_before[f] : res->formation_error[f];
    res->rewards[f + 1] =
        FollowerReward(m, sep.reward[f + 1], e, e_before[f], res->formation_error[f]);
  }
}

}  // namespace

Vec2 ActionToCommand(const WorldModel& model, double a0, double a1) {
  if (model.kinematics == Kinematics::kUnicycle) {
    return Vec2{a0 * model.v_max, a1 * model.w_max};
  }
  // Reference: a = 1.3·tanh(u) norm-clipped to 1; our a0, a1 are already tanh(u).
  return ClipNorm(Vec2{a0, a1} * (model.holonomic_gain * model.v_max), model.v_max);
}

double FormationError(const WorldState& state, int follower) {
  CEMRRL_CHECK(follower == 1 || follower == 2);
  const Vec2 err =
      state.robots[follower].position - state.robots[0].position - state.formation_world[follower - 1];
  return Norm(err);
}

void StepPedestrians(const WorldModel& model, OrcaSolver* orca, WorldState* state) {
  CEMRRL_CHECK(state != nullptr && orca != nullptr);
  ApplyBehaviours(model, state);
  scratch.velocities.resize(state->humans.size());
  std::span<Vec2> hv(scratch.velocities);
  PedestrianVelocities(*state, orca, hv);
  MoveHumans(model.time_step, hv, state);
  state->step += 1;
  state->time += model.time_step;
}

StepResult StepWorld(const WorldModel& model, const JointAction& action, Rng& rng,
                     OrcaSolver* orca, WorldState* state) {
  CEMRRL_CHECK(state != nullptr && orca != nullptr);
  CEMRRL_CHECK(state->outcome == Outcome::kRunning);
  StepResult res;
  ApplyBehaviours(model, state);

  // (1) pedestrians, (2) robots.
  scratch.velocities.resize(state->humans.size());
  std::span<Vec2> hv(scratch.velocities);
  PedestrianVelocities(*state, orca, hv);
  std::array<Vec2, kNumRobots> rv;
  std::array<double, kNumRobots> heading{};
  for (int i = 0; i < kNumRobots; ++i) {
    RobotCommand(model, state->robots[i], action[i * kActionDim], action[i * kActionDim + 1],
                 rng, &rv[i], &heading[i]);
  }
  if (!AllFinite(action, rv, hv)) {
    EndOnNumericalTrouble(model, state, &res);
    return res;
  }

  // (3) swept separations on the pre-move state.
  const Separation sep = Separations(model, *state, rv, hv);
  res.d_min = sep.spec;
  res.hit_pedestrian = sep.hit_pedestrian;
  res.hit_robot = sep.hit_robot;
  const std::array<double, 2> e_before{FormationError(*state, 1), FormationError(*state, 2)};
  const double dist_before = Norm(state->robots[0].position - state->robots[0].goal);

  // (4) move, (5) goal test.
  Move(model, rv, heading, hv, state);
  res.formation_error = {FormationError(*state, 1), FormationError(*state, 2)};
  const double dist_after = Norm(state->robots[0].position - state->robots[0].goal);
  const bool reached = dist_after < state->robots[0].radius;

  // (6) termination: collision > success > timeout.
  res.outcome = sep.collision                    ? Outcome::kCollision
                : reached                        ? Outcome::kSuccess
                : state->step >= model.max_steps ? Outcome::kTimeout
                                                 : Outcome::kRunning;
  res.terminated = res.outcome == Outcome::kCollision || res.outcome == Outcome::kSuccess;
  res.truncated = res.outcome == Outcome::kTimeout;
  state->outcome = res.outcome;

  // (7) rewards.
  Rewards(model, sep, reached, dist_before, dist_after, e_before, &res);
  return res;
}

}  // namespace cemrrl::sim
