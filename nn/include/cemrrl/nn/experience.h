// Plain records that cross between an actor and the learners (docs/architecture.md §1, §4): one env
// step as the learners see it, and a versioned set of policy weights. They live in nn/ because
// it is the one library both the actor (forward only) and the learners depend on; no
// behaviour here, so the actor never links learner code.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace cemrrl::nn {

inline constexpr int kRobots = 3;
inline constexpr int kActionDim = 2;  // per robot
inline constexpr int kJointAction = kRobots * kActionDim;

// One environment step (Algorithm 1's T_tau entry). Actions are the policy's outputs in
// [-1, 1] (tanh space) before execution noise; log_prob is the behaviour policy's.
struct Step {
  std::vector<float> obs;         // kRobots * obs_dim, robot-major
  std::vector<float> joint;       // joint_dim
  std::array<float, kJointAction> action{};
  std::array<float, kRobots> log_prob{};
  std::array<float, kRobots> reward{};  // extrinsic, per robot
  float r_int = 0.0f;             // filled by the intrinsic learner (0 for MR-SAC)
  bool terminated = false;        // collision or success: no bootstrap
  bool success = false;           // terminated because the leader reached its goal
  bool truncated = false;         // time limit (or numerical trouble)
  std::vector<float> next_obs;    // kRobots * obs_dim
  std::vector<float> next_joint;  // joint_dim
};

// Where a step came from: which env of which actor, which episode, which step of it, and
// the version of the weights that chose its actions.
struct StepInfo {
  int actor = 0;
  int env = 0;
  uint64_t episode = 0;    // unique per (actor, env) stream, increasing
  int t = 0;               // step index in the episode, 0-based
  int64_t policy_version = 0;
};

// Teacher demonstrations for behaviour cloning: per robot, the observations it saw and the
// actions the teacher (the scripted formation controller) chose, sample-major, so robot r's
// block is an [obs_dim, size] column-major matrix and its actions a [kActionDim, size] one.
struct Demonstrations {
  int obs_dim = 0;
  int64_t size = 0;  // steps
  int episodes = 0;  // kept episodes (successful ones only)
  std::array<std::vector<float>, kRobots> obs;
  std::array<std::vector<float>, kRobots> action;
};

// One published set of policy weights: robot i's flat actor parameters (nn::Policy layout),
// the architecture fingerprint shared by the three, and the version (= number of
// actor-critic updates that produced them; 0 = the initial weights).
struct PolicyWeights {
  int64_t version = 0;
  uint64_t fingerprint = 0;
  std::array<std::vector<float>, kRobots> robots;
};

}  // namespace cemrrl::nn
