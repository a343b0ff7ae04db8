// Observation builders (docs/behaviour.md §4). Everything is computed in double and written
// as float; scratch space lives on the stack (kMaxObservedHumans bounds it), so no view
// allocates.
#include "cemrrl/sim/observation.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "cemrrl/base/check.h"
#include "cemrrl/sim/geometry.h"

namespace cemrrl::sim {
namespace {

// Robot i's goal frame: x from p^i toward g^i. Rotation by −ρ with ρ = atan2(g − p),
// kept as (cos ρ, sin ρ) taken straight from the unit vector (no trig needed).
struct GoalFrame {
  Vec2 origin;
  double c = 1.0;
  double s = 0.0;
  // R(−ρ)·v.
  Vec2 Rotate(Vec2 v) const { return {c * v.x + s * v.y, -s * v.x + c * v.y}; }
};

GoalFrame MakeFrame(const Agent& self) {
  GoalFrame f;
  f.origin = self.position;
  const Vec2 to_goal = self.goal - self.position;
  const double d = Norm(to_goal);
  if (d > 0.0) {  // atan2(0, 0) = 0: the world frame when the robot sits on its goal
    f.c = to_goal.x / d;
    f.s = to_goal.y / d;
  }
  return f;
}

enum RowType { kPedestrianRow = 0, kLeaderRow = 1, kFollowerRow = 2 };

// One row (kRowDim values) describing `other` as seen by `self` in frame `f`.
void WriteRow(const GoalFrame& f, const Agent& self, const Agent& other, RowType type,
              float* out) {
  const Vec2 rel = other.position - self.position;
  const Vec2 rel_p = f.Rotate(rel);
  const Vec2 rel_v = f.Rotate(other.velocity - self.velocity);
  out[0] = static_cast<float>(rel_p.x);
  out[1] = static_cast<float>(rel_p.y);
  out[2] = static_cast<float>(rel_v.x);
  out[3] = static_cast<float>(rel_v.y);
  out[4] = static_cast<float>(other.radius);
  out[5] = static_cast<float>(self.radius + other.radius);
  out[6] = static_cast<float>(Norm(rel));
  out[7] = type == kPedestrianRow ? 1.0f : 0.0f;
  out[8] = type == kLeaderRow ? 1.0f : 0.0f;
  out[9] = type == kFollowerRow ? 1.0f : 0.0f;
}

// The two other robots' rows in robot order.
void WriteRobotRows(const GoalFrame& f, const Perception& p, int robot, float* out) {
  const Agent& self = p.robots[robot];
  for (int j = 0; j < kNumRobots; ++j) {
    if (j == robot) continue;
    WriteRow(f, self, p.robots[j], j == 0 ? kLeaderRow : kFollowerRow, out);
    out += kRowDim;
  }
}

void AddNoise(double sigma, Rng* rng, Agent* a) {
  a->position.x += sigma * rng->Normal();
  a->position.y += sigma * rng->Normal();
  a->velocity.x += sigma * rng->Normal();
  a->velocity.y += sigma * rng->Normal();
}

void CheckRobot(const Perception& p, int robot) {
  CEMRRL_CHECK_MSG(robot >= 0 && robot < kNumRobots, "robot %d", robot);
  CEMRRL_CHECK_MSG(p.humans.size() <= static_cast<size_t>(kMaxObservedHumans),
                   "%zu pedestrians > %d", p.humans.size(), kMaxObservedHumans);
}

}  // namespace

void Perceive(const WorldModel& model, const WorldState& state, int robot, Rng* noise_rng,
              Perception* out) {
  CEMRRL_CHECK(out != nullptr);
  CEMRRL_CHECK_MSG(robot >= 0 && robot < kNumRobots, "robot %d", robot);
  CEMRRL_CHECK_MSG(state.humans.size() <= static_cast<size_t>(kMaxObservedHumans),
                   "%zu pedestrians > %d", state.humans.size(), kMaxObservedHumans);
  out->robots = state.robots;
  // assign() reuses the vector's capacity: no allocation after the first step.
  out->humans.assign(state.humans.begin(), state.humans.end());
  if (noise_rng == nullptr || model.obs_noise <= 0.0) return;
  // Fixed draw order (robots, then pedestrians; x, y, vx, vy) for reproducibility.
  for (Agent& a : out->robots) AddNoise(model.obs_noise, noise_rng, &a);
  for (Agent& a : out->humans) AddNoise(model.obs_noise, noise_rng, &a);
}

Vec2 AlongHeading(Vec2 velocity, double heading) {
  const Vec2 h{std::cos(heading), std::sin(heading)};
  return h * Dot(velocity, h);
}

void TrackAgent(const Agent& measured, double gain, double dt, TrackerPrediction prediction,
                Agent* estimate, bool along_heading) {
  const Vec2 measured_velocity =
      along_heading ? AlongHeading(measured.velocity, measured.heading) : measured.velocity;
  const Vec2 velocity =
      prediction == TrackerPrediction::kMeasuredVelocity ? measured_velocity : estimate->velocity;
  const Vec2 predicted = estimate->position + velocity * dt;
  *estimate = measured;
  estimate->position = predicted + (measured.position - predicted) * gain;
  estimate->velocity = measured_velocity;
}

void TrackPerception(const Perception& measured, const TrackerSettings& tracker, int robot,
                     double dt, Perception* estimate) {
  if (estimate->humans.size() != measured.humans.size()) {
    *estimate = measured;
    return;
  }
  for (int j = 0; j < kNumRobots; ++j) {
    TrackAgent(measured.robots[j], tracker.gain, dt, tracker.prediction, &estimate->robots[j],
               tracker.self_along_heading && j == robot);
  }
  for (size_t j = 0; j < measured.humans.size(); ++j) {
    TrackAgent(measured.humans[j], tracker.gain, dt, tracker.prediction, &estimate->humans[j]);
  }
}

void SelfFeatures(const WorldState& state, const Perception& p, int robot,
                  std::span<float> out) {
  CheckRobot(p, robot);
  CEMRRL_CHECK(out.size() == static_cast<size_t>(kSelfDim));
  const Agent& self = p.robots[robot];
  const GoalFrame f = MakeFrame(self);
  const Vec2 v = f.Rotate(self.velocity);
  // cos(ψ − ρ), sin(ψ − ρ) by the angle-difference identities.
  const double cp = std::cos(self.heading), sp = std::sin(self.heading);
  out[0] = static_cast<float>(Norm(self.goal - self.position));
  out[1] = static_cast<float>(v.x);
  out[2] = static_cast<float>(v.y);
  out[3] = static_cast<float>(cp * f.c + sp * f.s);
  out[4] = static_cast<float>(sp * f.c - cp * f.s);
  out[5] = static_cast<float>(self.radius);
  out[6] = static_cast<float>(self.v_pref);
  Vec2 slot_err{};  // leader: zeros
  if (robot > 0) {
    // Formation-slot error p⁰ + f^i − p^i (f^i in the world frame), rotated.
    const Vec2 err = p.robots[0].position + state.formation_world[robot - 1] - self.position;
    slot_err = f.Rotate(err);
  }
  out[7] = static_cast<float>(slot_err.x);
  out[8] = static_cast<float>(slot_err.y);
}

void AllRows(const WorldState& /*state*/, const Perception& p, int robot,
             std::span<float> out) {
  CheckRobot(p, robot);
  const size_t n = p.humans.size();
  CEMRRL_CHECK(out.size() == (2 + n) * kRowDim);
  const Agent& self = p.robots[robot];
  const GoalFrame f = MakeFrame(self);
  float* row = out.data();
  WriteRobotRows(f, p, robot, row);
  row += 2 * kRowDim;
  for (size_t j = 0; j < n; ++j, row += kRowDim) {
    WriteRow(f, self, p.humans[j], kPedestrianRow, row);
  }
}

void MlpView(const WorldState& state, const Perception& p, int robot, int k_nearest,
             std::span<float> out) {
  CheckRobot(p, robot);
  CEMRRL_CHECK_MSG(k_nearest >= 0 && out.size() == static_cast<size_t>(MlpObsDim(k_nearest)),
                   "k_nearest %d, out.size() %zu", k_nearest, out.size());
  SelfFeatures(state, p, robot, out.first(kSelfDim));
  const Agent& self = p.robots[robot];
  const GoalFrame f = MakeFrame(self);
  float* row = out.data() + kSelfDim;
  WriteRobotRows(f, p, robot, row);
  row += 2 * kRowDim;
  // K nearest pedestrians by (perceived) centre distance; ties broken by index.
  std::array<std::pair<double, int>, kMaxObservedHumans> order;
  const int n = static_cast<int>(p.humans.size());
  for (int j = 0; j < n; ++j) order[j] = {AbsSq(p.humans[j].position - self.position), j};
  const int k = std::min(k_nearest, n);
  std::partial_sort(order.begin(), order.begin() + k, order.begin() + n);
  for (int r = 0; r < k; ++r, row += kRowDim) {
    WriteRow(f, self, p.humans[order[r].second], kPedestrianRow, row);
  }
  std::fill(row, out.data() + out.size(), 0.0f);  // zero rows when fewer than K
}

void AttentionView(const WorldState& state, const Perception& p, int robot,
                   std::span<float> out) {
  CheckRobot(p, robot);
  CEMRRL_CHECK(out.size() == kSelfDim + (2 + p.humans.size()) * kRowDim);
  SelfFeatures(state, p, robot, out.first(kSelfDim));
  AllRows(state, p, robot, out.subspan(kSelfDim));
}

void JointView(const WorldState& state, std::span<const Perception> perceptions,
               std::span<float> out) {
  CEMRRL_CHECK(perceptions.size() == static_cast<size_t>(kNumRobots));
  CEMRRL_CHECK(out.size() == static_cast<size_t>(kJointDim));
  std::array<float, (2 + kMaxObservedHumans) * kRowDim> rows;
  for (int i = 0; i < kNumRobots; ++i) {
    const Perception& p = perceptions[i];
    std::span<float> block = out.subspan(i * kJointPerRobot, kJointPerRobot);
    SelfFeatures(state, p, i, block.first(kSelfDim));
    // Mean over all of robot i's rows (robots and pedestrians), column by column.
    const int n_rows = 2 + static_cast<int>(p.humans.size());
    AllRows(state, p, i, std::span<float>(rows.data(), n_rows * kRowDim));
    for (int c = 0; c < kRowDim; ++c) {
      double sum = 0.0;
      for (int r = 0; r < n_rows; ++r) sum += rows[r * kRowDim + c];
      block[kSelfDim + c] = static_cast<float>(sum / n_rows);
    }
  }
}

}  // namespace cemrrl::sim
