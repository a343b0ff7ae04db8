// The learner process with the run's stream range. Every received sample whose (actor_id,
// env_id) lies outside it is refused and counted as rejected (cemrrl/status, the log line)
// before any per-stream state exists, so a flood with a new actor id per sample costs no
// memory. LearnerProcessOptions (learner/include) has no field for the range yet; until it
// has, `cemrrl learner` calls this overload, and the one without a range keeps the episode
// assembler's fixed cap only (EpisodeAssembler::kDefaultMaxStreams).
#pragma once

#include <atomic>
#include <cstdint>

#include "cemrrl/base/result.h"
#include "cemrrl/run/learner_process.h"

namespace cemrrl::run {

struct StreamRange {
  uint32_t num_actors = 0;      // distributed.num_actors of the whole cluster (every host)
  uint32_t envs_per_actor = 0;  // distributed.envs_per_actor
};

// As RunLearnerProcess(options, stop), enforcing `streams`; InvalidArgument naming the
// field if either count is 0.
Status RunLearnerProcess(const LearnerProcessOptions& options, const StreamRange& streams,
                         const std::atomic<bool>& stop);

}  // namespace cemrrl::run
