// Observation builders (docs/behaviour.md §4). Everything is expressed in robot i's goal
// frame: x axis from its perceived position p^i toward its goal g^i (ρ = atan2(g − p)). Rows
// hold relative position p_j − p_i and relative velocity v_j − v_i rotated into that frame.
// No builder allocates (stack scratch bounded by kMaxObservedHumans).
#pragma once

#include <array>
#include <span>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::sim {

inline constexpr int kSelfDim = 9;   // d_goal, v'x, v'y, cos, sin, radius, v_pref, slot err (2)
inline constexpr int kRowDim = 10;   // rel pos (2), rel vel (2), r_j, r_i + r_j, dist, one-hot (3)
inline constexpr int kJointPerRobot = kSelfDim + kRowDim;
inline constexpr int kJointDim = kNumRobots * kJointPerRobot;
inline constexpr int kMaxObservedHumans = 32;  // CHECKed by every builder

// MLP view of a model: self ‖ 2 robot rows ‖ k_nearest pedestrian rows.
inline constexpr int MlpObsDim(int k_nearest) { return kSelfDim + (2 + k_nearest) * kRowDim; }

// A noisy "perceived" copy of the world, drawn once per step per robot so that every view
// (MLP, attention, joint) of robot i in that step sees the same measurement.
struct Perception {
  std::array<Agent, kNumRobots> robots;
  std::vector<Agent> humans;
};

// Robot i's perception: every observed position and velocity perturbed by N(0, obs_noise²)
// (its own state too); radii, v_pref, headings, goals and formation offsets are known
// exactly. noise_rng may be null (no noise); obs_noise == 0 draws nothing.
void Perceive(const WorldModel& model, const WorldState& state, int robot, Rng* noise_rng,
              Perception* out);

// One step of the position tracker (WorldModel::perception_filter, residual_filter):
// estimate ← prediction + gain·(measurement − prediction), where the prediction moves the
// last estimate's position for dt by the velocity `prediction` names. Everything else (the
// velocity included) is taken as measured: filtered velocities lag when pedestrians turn,
// and that costs the controller more than their noise (docs/results/journal.md §7).
// With along_heading (a robot tracking itself, WorldModel::tracker_self_along_heading), the
// measured velocity is first projected onto the measured heading (AlongHeading).
void TrackAgent(const Agent& measured, double gain, double dt, TrackerPrediction prediction,
                Agent* estimate, bool along_heading = false);
// Tracks every agent of robot `robot`'s perception (robot's own velocity along its heading
// when tracker.self_along_heading); a change in the number of pedestrians restarts it.
void TrackPerception(const Perception& measured, const TrackerSettings& tracker, int robot,
                     double dt, Perception* estimate);
// velocity's component along the unit vector of heading, as a vector.
Vec2 AlongHeading(Vec2 velocity, double heading);

// Self part (kSelfDim values) of robot i: d_goal, v' (2), cos(ψ − ρ), sin(ψ − ρ), radius,
// v_pref, slot error p⁰ + f^i − p^i rotated (zeros for the leader; f^i =
// state.formation_world[i − 1]). Positions come from p (perceived).
void SelfFeatures(const WorldState& state, const Perception& p, int robot, std::span<float> out);

// All rows of robot i: the 2 other robots first (robot order), then every pedestrian in
// index order; out.size() == (2 + num_humans) * kRowDim.
void AllRows(const WorldState& state, const Perception& p, int robot, std::span<float> out);

// MLP view: self ‖ other robots' rows ‖ K nearest pedestrians by distance (zero rows when
// fewer); out.size() == MlpObsDim(K).
void MlpView(const WorldState& state, const Perception& p, int robot, int k_nearest,
             std::span<float> out);

// Attention view: self part, then all rows (out.size() == kSelfDim + (2 + N) * kRowDim).
void AttentionView(const WorldState& state, const Perception& p, int robot, std::span<float> out);

// Joint observation for the intrinsic networks: concat over robots of
// [self ‖ mean of that robot's rows]; out.size() == kJointDim. `perceptions` per robot.
void JointView(const WorldState& state, std::span<const Perception> perceptions,
               std::span<float> out);

}  // namespace cemrrl::sim
