// The five CEMRRL topics (docs/architecture.md §3): names, QoS profiles and Topic<T>.
#pragma once

#include <chrono>
#include <cstdint>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/entity.h"
#include "cemrrl/idl/messages.h"
#include "cemrrl/idl/participant.h"

namespace cemrrl::idl {

enum class TopicKind { kTransition, kTrajectory, kPolicyWeights, kEpisodeStats, kStatus };

template <typename T>
struct TopicTraits;
template <>
struct TopicTraits<TransitionMsg> {
  static constexpr TopicKind kKind = TopicKind::kTransition;
  static constexpr const char* kName = "cemrrl/transition";
};
template <>
struct TopicTraits<TrajectoryMsg> {
  static constexpr TopicKind kKind = TopicKind::kTrajectory;
  static constexpr const char* kName = "cemrrl/trajectory";
};
template <>
struct TopicTraits<PolicyWeightsMsg> {
  static constexpr TopicKind kKind = TopicKind::kPolicyWeights;
  static constexpr const char* kName = "cemrrl/policy_weights";
};
template <>
struct TopicTraits<EpisodeStatsMsg> {
  static constexpr TopicKind kKind = TopicKind::kEpisodeStats;
  static constexpr const char* kName = "cemrrl/episode_stats";
};
template <>
struct TopicTraits<StatusMsg> {
  static constexpr TopicKind kKind = TopicKind::kStatus;
  static constexpr const char* kName = "cemrrl/status";
};

// Per-endpoint knobs on top of the topic's fixed profile (qos.cc):
//   transition, trajectory, episode_stats: reliable, keep-all, volatile, resource limits;
//   policy_weights: reliable, transient-local, keep-last 1, durability service keep-last 1;
//   status: reliable, keep-last 1, volatile. All: automatic liveliness with `lease`.
struct EndpointOptions {
  // Keep-all topics: max samples held (reader: what a slow learner buffers before the
  // writers block; writer: unacknowledged samples). 0 = the topic default
  // (transition 4096, trajectory 64, episode_stats 4096). Ignored for keep-last topics.
  int32_t max_samples = 0;
  std::chrono::milliseconds max_blocking{1000};  // how long Write may block (reliable)
  std::chrono::milliseconds lease{3000};         // automatic liveliness lease
  // Writer only: pack consecutive writes into large datagrams (Cyclone write batching,
  // what ddsperf uses) until Writer::Flush() or a full datagram: ~1.6x the samples/s of
  // unbatched ~1.5 KB transitions across processes (docs/benchmarks.md); a sample may wait for Flush.
  bool batch_writes = false;
  // Reader only: when Take had to wait, it sleeps this long after the first sample
  // arrives so a burst is taken in one call (fewer wake-ups; ~2x samples/s across
  // processes on a loaded 2-core host at 1 ms). Adds up to this much latency.
  std::chrono::microseconds coalesce{0};
};

// Default keep-all depth of a topic (0 for keep-last topics).
int32_t DefaultMaxSamples(TopicKind kind);

// Move-only DDS topic of message type T on a participant.
template <typename T>
class Topic {
 public:
  static Result<Topic> Create(const Participant& participant);
  int32_t handle() const { return topic_.get(); }
  const char* name() const { return TopicTraits<T>::kName; }

 private:
  Topic() = default;
  detail::Entity topic_;
};

}  // namespace cemrrl::idl
