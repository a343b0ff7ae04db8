// Private: the only bridge between messages.h and the idlc-generated C types, which
// appear in convert.cc alone (docs/architecture.md §4).
#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/messages.h"
#include "cemrrl/idl/topic.h"

namespace cemrrl::idl::detail {

const dds_topic_descriptor_t* Descriptor(TopicKind kind);

// Instances (keys) a writer has registered. A registered instance stays alive while no
// sample of it is unacknowledged; otherwise Cyclone re-creates it (id, hash entry, GC
// request) on every write, which halved transition throughput.
struct InstanceCache {
  static constexpr size_t kMaxRegistered = 4096;  // beyond this, write unregistered
  std::vector<uint64_t> keys;                     // (actor_id << 32) | env_id
  std::vector<float> packed;  // the Step floats of the sample being written, reused
};

// Packs the step's vectors into instances->packed (the C sample borrows it) and writes;
// registers the (actor, env) instance on its first write.
Status WriteSample(dds_entity_t writer, InstanceCache* instances, const TransitionMsg& msg);
Status WriteSample(dds_entity_t writer, const TrajectoryMsg& msg);
Status WriteSample(dds_entity_t writer, const PolicyWeightsMsg& msg);
Status WriteSample(dds_entity_t writer, const EpisodeStatsMsg& msg);
Status WriteSample(dds_entity_t writer, const StatusMsg& msg);

// C samples owned by one reader. Cyclone's deserialiser reuses a sequence buffer whose
// _maximum suffices (_release = true), so steady-state takes allocate nothing.
struct TakeCache {
  explicit TakeCache(TopicKind kind) : desc(Descriptor(kind)) {}
  ~TakeCache();
  TakeCache(const TakeCache&) = delete;
  TakeCache& operator=(const TakeCache&) = delete;
  void Grow(size_t n);  // at least n zeroed samples

  const dds_topic_descriptor_t* desc;
  std::vector<void*> samples;
  std::vector<dds_sample_info_t> infos;
};

// Takes up to max valid samples into *out, reusing existing elements; out->size()
// becomes the count. Cyclone deserialises into the cache's C samples, whose buffers are
// kept between calls (no per-sample malloc), then they are copied out.
Result<size_t> TakeSamples(dds_entity_t reader, TakeCache* cache, size_t max,
                           std::vector<TransitionMsg>* out);
Result<size_t> TakeSamples(dds_entity_t reader, TakeCache* cache, size_t max,
                           std::vector<TrajectoryMsg>* out);
Result<size_t> TakeSamples(dds_entity_t reader, TakeCache* cache, size_t max,
                           std::vector<PolicyWeightsMsg>* out);
Result<size_t> TakeSamples(dds_entity_t reader, TakeCache* cache, size_t max,
                           std::vector<EpisodeStatsMsg>* out);
Result<size_t> TakeSamples(dds_entity_t reader, TakeCache* cache, size_t max,
                           std::vector<StatusMsg>* out);

}  // namespace cemrrl::idl::detail
