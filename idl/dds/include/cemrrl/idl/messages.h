// Plain C++ messages that cross a process boundary (docs/architecture.md §3–4). They
// mirror idl/dds/cemrrl_topics.idl; the generated DDS types never leave idl/dds/src.
// Arrays are flat and row-major: obs is [robot][obs_dim], action is [robot][action_dim].
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cemrrl::idl {

// Episode outcome; precedence collision > success > timeout (docs/behaviour.md §2).
enum class Outcome : uint8_t { kRunning = 0, kSuccess = 1, kCollision = 2, kTimeout = 3 };

// One environment step of all robots. next_joint_obs is always filled (the intrinsic
// learner scores step t from this sample alone); next_obs only on the last step
// (terminated || truncated) — inside an episode o'_t is the next step's obs.
struct StepMsg {
  uint32_t t = 0;
  uint64_t policy_version = 0;
  std::vector<float> obs;             // [robot][obs_dim] policy (MLP) view o^i_t
  std::vector<float> joint_obs;       // joint observation at t (intrinsic nets)
  std::vector<float> next_joint_obs;  // joint observation at t+1
  std::vector<float> action;          // [robot][action_dim]
  std::vector<float> log_prob;        // [robot]
  std::vector<float> reward_ext;      // [robot]
  bool terminated = false;            // collision / success: no bootstrap
  bool truncated = false;             // timeout: bootstrap from next_obs
  Outcome outcome = Outcome::kRunning;
  std::vector<float> next_obs;        // [robot][obs_dim] on the last step, else empty

  bool last() const { return terminated || truncated; }
  bool operator==(const StepMsg&) const = default;
};

// cemrrl/transition, keyed by (actor_id, env_id).
struct TransitionMsg {
  std::string run_id;
  uint32_t actor_id = 0;
  uint32_t env_id = 0;
  uint64_t episode_id = 0;
  uint64_t actor_instance = 0;  // random per actor process
  StepMsg step;
  bool operator==(const TransitionMsg&) const = default;
};

// cemrrl/trajectory: a whole episode scored by the intrinsic learner.
struct TrajectoryMsg {
  std::string run_id;
  uint32_t actor_id = 0;
  uint32_t env_id = 0;
  uint64_t episode_id = 0;
  uint64_t actor_instance = 0;  // its Transitions'
  uint64_t intrinsic_version = 0;
  std::vector<StepMsg> steps;
  std::vector<float> r_int;  // [step], aligned with steps
  double beta = 0.0;         // beta after the episode's last fast update (CEMRRL actor loss)
  // Metrics only (learner_metrics.csv): r_int's per-step mean terms, the last fast update's
  // losses and the episode's scoring / fast-update seconds; never used for learning.
  double novelty = 0.0, bonus = 0.0, entropy_term = 0.0;
  double rnd_loss = 0.0, inverse_loss = 0.0, beta_loss = 0.0;
  double score_seconds = 0.0, update_seconds = 0.0;
  bool operator==(const TrajectoryMsg&) const = default;
};

// cemrrl/policy_weights (keyless, newest wins). checksum = WeightsChecksum(*this).
struct PolicyWeightsMsg {
  std::string run_id;
  uint64_t version = 0;
  uint64_t architecture = 0;                   // network layout fingerprint
  std::vector<std::vector<float>> robot_params;  // [robot] flat parameters of pi^i
  uint64_t checksum = 0;
  // Random per learner process, the same in its Status: lets an actor tell a second or
  // restarted learner from the one it follows (not covered by the checksum).
  uint64_t instance = 0;
  bool operator==(const PolicyWeightsMsg&) const = default;
};

// cemrrl/episode_stats, keyed by actor_id.
struct EpisodeStatsMsg {
  std::string run_id;
  uint32_t actor_id = 0;
  uint32_t env_id = 0;
  uint64_t episode_id = 0;
  Outcome outcome = Outcome::kRunning;
  float nav_time = 0.0f;    // s
  float afe = 0.0f;         // m, average formation error
  float return_ext = 0.0f;  // sum over steps of the robot-mean r_ext
  float return_int = 0.0f;  // same for r_int; 0 when the publisher does not know it
  uint64_t policy_version = 0;
  uint32_t steps = 0;
  bool operator==(const EpisodeStatsMsg&) const = default;
};

// Why a received sample was dropped (validate.h). Order is the Status wire order.
enum class RejectCause : uint8_t {
  kRunId = 0,       // run id differs from ours
  kDims = 1,        // vector sizes do not match the expected layout
  kNonFinite = 2,   // NaN or Inf in a float
  kFingerprint = 3, // unknown architecture fingerprint
  kChecksum = 4,    // weights checksum mismatch
  kOther = 5,       // a value out of range: outcome, stream ids, step index, reward bound
};
inline constexpr int kNumRejectCauses = 6;
const char* RejectCauseName(RejectCause cause);

// Drop counts per cause; carried by StatusMsg.
struct RejectCounters {
  std::array<uint64_t, kNumRejectCauses> by_cause{};
  uint64_t total() const;
  bool operator==(const RejectCounters&) const = default;
};

// cemrrl/status, keyed by process_id; ~1 Hz.
inline constexpr size_t kAckFields = 5;  // StatusMsg::acked words per stream

struct StatusMsg {
  std::string run_id;
  std::string process_id;  // unique per process, e.g. "actor-2"
  std::string role;        // "actor", "learner-intrinsic", "learner-ac", ...
  uint32_t pid = 0;
  uint64_t steps = 0;
  uint64_t updates = 0;
  uint64_t policy_version = 0;
  RejectCounters rejects;
  float steps_per_s = 0.0f;
  float updates_per_s = 0.0f;
  float wait_s = 0.0f;     // cumulative: waited for input (gates, empty Take)
  float blocked_s = 0.0f;  // cumulative: held by back-pressure on output
  uint64_t episodes = 0;          // episodes produced (actor) / ingested (learner)
  uint64_t dropped_episodes = 0;  // dropped whole: a missing / out-of-order step, or backlog
  uint64_t instance = 0;          // learner processes: as PolicyWeightsMsg::instance; else 0
  // learner-ac: (actor_id, env_id, actor_instance, episode_id, checkpointed) per stream
  // (kAckFields words each): the newest episode it holds, and 1 + the newest its last written
  // checkpoint holds (0: none), which a crash of the learner cannot lose. Empty from other
  // roles.
  std::vector<uint64_t> acked;
  bool operator==(const StatusMsg&) const = default;
};

}  // namespace cemrrl::idl
