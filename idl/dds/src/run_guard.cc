#include "cemrrl/idl/run_guard.h"

#include <vector>

#include "cemrrl/idl/endpoints.h"

namespace cemrrl::idl {

Result<std::optional<StatusMsg>> FindLiveConflict(
    const Participant& participant, const std::string& run_id,
    const std::function<bool(const StatusMsg&)>& conflicts, std::chrono::milliseconds window,
    std::chrono::milliseconds quiet) {
  using Clock = std::chrono::steady_clock;
  if (window.count() <= 0) return std::optional<StatusMsg>();
  CEMRRL_ASSIGN_OR_RETURN(auto topic, Topic<StatusMsg>::Create(participant));
  CEMRRL_ASSIGN_OR_RETURN(auto reader, Reader<StatusMsg>::Create(participant, topic, run_id));
  const Clock::time_point t0 = Clock::now();
  std::vector<StatusMsg> batch;
  for (;;) {
    const auto elapsed = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0);
    if (elapsed >= window) return std::optional<StatusMsg>();
    if (elapsed >= quiet) {
      CEMRRL_ASSIGN_OR_RETURN(int writers, reader.MatchedWriters());
      if (writers == 0) return std::optional<StatusMsg>();
    }
    const auto step = std::min(std::chrono::milliseconds(50), window - elapsed);
    CEMRRL_ASSIGN_OR_RETURN(size_t n, reader.Take(&batch, 64, step));
    for (size_t i = 0; i < n; ++i) {
      if (batch[i].run_id == run_id && conflicts(batch[i])) return std::optional<StatusMsg>(batch[i]);
    }
  }
}

}  // namespace cemrrl::idl
