// Validation of every received sample, in one place (docs/architecture.md §3): a sample with a
// foreign run id, wrong dimensions, NaN/Inf, an unknown architecture fingerprint, a bad
// weights checksum, or a value outside the run's range (stream ids, step index, reward
// magnitude) is dropped, counted per cause and logged once per cause. Whoever sent it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cemrrl/idl/messages.h"

namespace cemrrl::idl {

// What a receiver expects. Dimensions are per robot unless named joint.
struct ExpectedLayout {
  std::string run_id;
  uint32_t num_robots = 3;
  uint32_t obs_dim = 0;        // policy (MLP) observation of one robot
  uint32_t joint_obs_dim = 0;  // joint observation of the intrinsic nets
  uint32_t action_dim = 2;
  std::vector<uint64_t> architectures;  // accepted PolicyWeights fingerprints
  std::vector<uint64_t> param_counts;   // [robot] parameters of pi^i; empty = any size
  // Stream ids of the whole run (every host's actors): actor_id < num_actors, env_id <
  // envs_per_actor. A receiver that keys state by stream must set both, so a flood of new
  // ids is refused before it costs memory; 0 = not checked.
  uint32_t num_actors = 0;
  uint32_t envs_per_actor = 0;
  // Steps per episode (the scenario's max_steps): step t < max_steps, a trajectory or an
  // EpisodeStats has at most max_steps steps, so one stream's open episode is bounded too;
  // 0 = not checked.
  uint32_t max_steps = 0;
};

// Bound on |reward| of one step (reward_ext per robot, r_int): the shaped rewards are O(10)
// and r_int O(100) at most, so anything beyond is a sender's bug, and one such sample would
// dominate a critic's targets for thousands of updates.
inline constexpr float kMaxAbsStepReward = 1e6f;

struct Rejection {
  RejectCause cause;
  std::string detail;  // names the field and the bad value
};

// The first reason to drop msg, or nullopt if it is acceptable. Pure functions.
std::optional<Rejection> Check(const TransitionMsg& msg, const ExpectedLayout& layout);
std::optional<Rejection> Check(const TrajectoryMsg& msg, const ExpectedLayout& layout);
std::optional<Rejection> Check(const PolicyWeightsMsg& msg, const ExpectedLayout& layout);
std::optional<Rejection> Check(const EpisodeStatsMsg& msg, const ExpectedLayout& layout);
std::optional<Rejection> Check(const StatusMsg& msg, const ExpectedLayout& layout);

// 64-bit FNV-1a over version, architecture, the per-robot sizes and the parameter bytes
// (taken 8 bytes at a time). Writers set msg.checksum = WeightsChecksum(msg).
uint64_t WeightsChecksum(const PolicyWeightsMsg& msg);

// Counts and logs (spdlog warn, once per cause) the samples it drops. Not thread-safe:
// one Validator per receiving thread, or external locking.
class Validator {
 public:
  explicit Validator(ExpectedLayout layout) : layout_(std::move(layout)) {}

  // True if msg passes Check; otherwise counts and (first time per cause) logs it.
  template <typename T>
  bool Accept(const T& msg) {
    std::optional<Rejection> rejection = Check(msg, layout_);
    if (!rejection) return true;
    Reject(*rejection);
    return false;
  }

  // Removes rejected samples from *msgs (order kept); returns how many were dropped.
  template <typename T>
  size_t DropInvalid(std::vector<T>* msgs) {
    size_t kept = 0;
    for (size_t i = 0; i < msgs->size(); ++i) {
      if (!Accept((*msgs)[i])) continue;
      if (kept != i) std::swap((*msgs)[kept], (*msgs)[i]);  // swap keeps buffers alive
      ++kept;
    }
    const size_t dropped = msgs->size() - kept;
    msgs->resize(kept);
    return dropped;
  }

  const RejectCounters& counters() const { return counters_; }
  const ExpectedLayout& layout() const { return layout_; }

 private:
  void Reject(const Rejection& rejection);

  ExpectedLayout layout_;
  RejectCounters counters_;
  std::array<bool, kNumRejectCauses> logged_{};
};

}  // namespace cemrrl::idl
