// One run id, one learner (and one launcher): before a process publishes anything it
// listens to the run's cemrrl/status for a moment and refuses to start beside a live process
// it would clash with (a second `cemrrl learner` with the same run id and role would give
// the actors two interleaved weight streams).
#pragma once

#include <chrono>
#include <functional>
#include <optional>
#include <string>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/messages.h"
#include "cemrrl/idl/participant.h"

namespace cemrrl::idl {

// Listens on cemrrl/status of `run_id` for up to `window` and returns the first Status for
// which `conflicts` holds, nullopt if none came. Only live processes send Status (best
// effort, volatile: nothing is replayed), so a crashed predecessor whose DDS entities
// still linger until their lease ends is no conflict. Returns nullopt after `quiet`
// already when no Status writer of the run has been discovered by then.
Result<std::optional<StatusMsg>> FindLiveConflict(
    const Participant& participant, const std::string& run_id,
    const std::function<bool(const StatusMsg&)>& conflicts, std::chrono::milliseconds window,
    std::chrono::milliseconds quiet);

}  // namespace cemrrl::idl
