// Private: the only bridge between messages.h and the idlc-generated C types, which
// appear in convert.cc alone (STYLE rule 8).
#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/messages.h"
#include "cemrrl/idl/topic.h"

namespace cemrrl::idl::detail {

const dds_topic_descriptor_t* Descriptor(TopicKind kind);

// Serialises msg without copying its vectors (the C sample borrows them) and writes it.
Status WriteSample(dds_entity_t writer, const TransitionMsg& msg);
Status WriteSample(dds_entity_t writer, const TrajectoryMsg& msg);
Status WriteSample(dds_entity_t writer, const PolicyWeightsMsg& msg);
Status WriteSample(dds_entity_t writer, const EpisodeStatsMsg& msg);
Status WriteSample(dds_entity_t writer, const StatusMsg& msg);

// Takes up to max valid samples with loans (returned before this returns) into *out,
// reusing existing elements; out->size() becomes the count.
Result<size_t> TakeSamples(dds_entity_t reader, size_t max, std::vector<TransitionMsg>* out);
Result<size_t> TakeSamples(dds_entity_t reader, size_t max, std::vector<TrajectoryMsg>* out);
Result<size_t> TakeSamples(dds_entity_t reader, size_t max, std::vector<PolicyWeightsMsg>* out);
Result<size_t> TakeSamples(dds_entity_t reader, size_t max, std::vector<EpisodeStatsMsg>* out);
Result<size_t> TakeSamples(dds_entity_t reader, size_t max, std::vector<StatusMsg>* out);

}  // namespace cemrrl::idl::detail
