// A correctness anchor for the SAC core outside our task: the classic pendulum swing-up
// (Gym's Pendulum-v1 dynamics), learned by MultiRobotSac itself. Published SAC figures
// exist for it (about -200 after 20k steps, about -150 for tuned runs), so when our SAC
// falls short here the bug is in the core, not in the formation task.
//
// MultiRobotSac is a three-agent CTDE learner, so the anchor is a team of three independent
// pendulums: robot i's observation is its pendulum's (cos th, sin th, th_dot), its first
// action component (x 2) is the torque, the second is unused, and its reward is that
// pendulum's -cost. Robot i's centralised critic sees the other two pendulums as irrelevant
// inputs, which is the harder version of the single-agent problem.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "cemrrl/base/rng.h"

namespace cemrrl::learner {

// One pendulum, exactly Pendulum-v1: g = 10, m = l = 1, dt = 0.05, |torque| <= 2,
// |th_dot| <= 8, cost = angle(th)^2 + 0.1 th_dot^2 + 0.001 u^2, 200-step episodes.
class Pendulum {
 public:
  static constexpr int kObsDim = 3;
  static constexpr int kEpisodeSteps = 200;
  // th ~ U(-pi, pi), th_dot ~ U(-1, 1).
  void Reset(Rng* rng);
  // Applies torque 2 * clip(action, -1, 1); returns the reward (-cost of the current state).
  double Step(double action);
  void Observe(float* out) const;  // cos th, sin th, th_dot
  double theta() const { return theta_; }
  double theta_dot() const { return theta_dot_; }
  void Set(double theta, double theta_dot) { theta_ = theta, theta_dot_ = theta_dot; }

 private:
  double theta_ = 0, theta_dot_ = 0;
};

struct PendulumAnchorOptions {
  uint64_t seed = 1;
  int64_t steps = 20000;        // env steps of the team (each pendulum takes this many)
  int64_t learning_starts = 100;
  int64_t eval_every = 1000;    // steps between deterministic evaluations
  int eval_episodes = 10;       // per evaluation, each of the three pendulums
  int batch_size = 256;
  double lr = 1e-3;             // RL Zoo's Pendulum SAC
  double gamma = 0.99;
  double tau = 0.005;
  double initial_alpha = 1.0;   // SB3's ent_coef "auto" starts at 1
  double target_entropy = -2.0; // -1 per action dimension
  std::vector<int> hidden = {256, 256};
};

struct PendulumEval {
  int64_t step = 0;       // env steps trained
  double mean_return = 0; // deterministic, per pendulum episode
  double min_return = 0, max_return = 0;
  double seconds = 0;     // wall time so far
};

// Trains and returns one evaluation per eval_every steps (the first at step 0, untrained).
// on_eval (optional) sees each as it is made.
std::vector<PendulumEval> RunPendulumAnchor(
    const PendulumAnchorOptions& options,
    const std::function<void(const PendulumEval&)>& on_eval = {});

// Mean return per pendulum episode of uniformly random actions (the floor a test compares to).
double RandomPendulumReturn(uint64_t seed, int episodes);

}  // namespace cemrrl::learner
