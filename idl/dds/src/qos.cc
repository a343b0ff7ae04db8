#include "qos.h"

namespace cemrrl::idl {

int32_t DefaultMaxSamples(TopicKind kind) {
  switch (kind) {
    case TopicKind::kTransition: return 4096;   // ~8 MB of 2 KB steps
    case TopicKind::kTrajectory: return 64;     // ~10 MB of 150 KB episodes
    case TopicKind::kEpisodeStats: return 4096;
    case TopicKind::kPolicyWeights:
    case TopicKind::kStatus: return 0;
  }
  return 0;
}

namespace detail {
namespace {

dds_duration_t ToDds(std::chrono::milliseconds d) { return DDS_MSECS(d.count()); }

// Reliable keep-all bounded by max_samples: a full reader stops acknowledging, the
// writer's history fills and dds_write blocks (back-pressure instead of loss).
void SetKeepAllReliable(dds_qos_t* qos, TopicKind kind, const EndpointOptions& options) {
  const int32_t limit = options.max_samples > 0 ? options.max_samples : DefaultMaxSamples(kind);
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, ToDds(options.max_blocking));
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  dds_qset_resource_limits(qos, limit, DDS_LENGTH_UNLIMITED, limit);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
}

}  // namespace

QosPtr EndpointQos(TopicKind kind, const EndpointOptions& options) {
  QosPtr qos(dds_create_qos());
  dds_qset_liveliness(qos.get(), DDS_LIVELINESS_AUTOMATIC, ToDds(options.lease));
  dds_qset_destination_order(qos.get(), DDS_DESTINATIONORDER_BY_RECEPTION_TIMESTAMP);
  switch (kind) {
    case TopicKind::kTransition:
    case TopicKind::kTrajectory:
    case TopicKind::kEpisodeStats:
      SetKeepAllReliable(qos.get(), kind, options);
      break;
    case TopicKind::kPolicyWeights:
      // Late joiners are served from the durability-service history (measured on 0.10.2),
      // so it is set explicitly, keep-last 1, on every side.
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, ToDds(options.max_blocking));
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_durability_service(qos.get(), 0, DDS_HISTORY_KEEP_LAST, 1, DDS_LENGTH_UNLIMITED,
                                  DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
      break;
    case TopicKind::kStatus:
      // Reliable although periodic: the actor-critic learner's last status before it exits
      // carries the acknowledgements its actors wait for, and a best-effort one lost beside a
      // burst of weights fragments left them lingering until their deadline. Keep-last 1
      // never blocks the writer, and a deleted writer delivers it before it goes.
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, ToDds(options.max_blocking));
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
      break;
  }
  return qos;
}

QosPtr PartitionQos(const std::string& run_id) {
  QosPtr qos(dds_create_qos());
  dds_qset_partition1(qos.get(), run_id.c_str());
  return qos;
}

}  // namespace detail
}  // namespace cemrrl::idl
