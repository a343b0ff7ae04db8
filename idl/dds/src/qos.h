// Private: the QoS profiles of docs/architecture.md §3 as Cyclone dds_qos_t.
#pragma once

#include <dds/dds.h>

#include <memory>
#include <string>

#include "cemrrl/idl/topic.h"

namespace cemrrl::idl::detail {

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

// Topic / reader / writer QoS of `kind` (the same on every side so they always match).
QosPtr EndpointQos(TopicKind kind, const EndpointOptions& options);
// Publisher / subscriber QoS: the run id as the only partition.
QosPtr PartitionQos(const std::string& run_id);

}  // namespace cemrrl::idl::detail
