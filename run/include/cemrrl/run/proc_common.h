// Shared by `cemrrl actor` and `cemrrl learner` (the distributed processes): stop signals,
// the run's config with its DDS settings, and the effective run id.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/security.h"
#include "cemrrl/proto/config.pb.h"

namespace cemrrl::run {

// Installs SIGINT/SIGTERM handlers that only set the returned flag (async-signal-safe); the
// process loops poll it at least every ~100 ms and shut down cleanly.
const std::atomic<bool>& InstallStopSignals();
// Sets that flag as a signal would: the process stops for a reason of its own (e.g. it can
// no longer write its checkpoints) through the same clean shutdown.
void RequestStop();

// What the distributed processes read from flags.
// Set by a launcher for the processes it starts: the GUID of its monitor's DDS participant
// (RunMonitor::participant_guid). Its actors wait for that monitor's EpisodeStats reader
// before their first episode, so the launcher's metrics.csv misses none of them even when
// another host's monitor matched first.
inline constexpr char kMonitorParticipantEnv[] = "CEMRRL_MONITOR_PARTICIPANT";

struct ProcFlags {
  std::string config;
  std::vector<std::string> sets;
  std::string run_id;  // empty = config.run_id
  bool lockstep = false;  // same as --set distributed.lockstep=true
  std::optional<int64_t> episodes;  // unset = from the config; below 1 is refused
  bool until_stopped = false;       // --until-stopped: no episode budget, a signal stops it
  std::string security;  // --security DIR: same as --set distributed.security.dir=DIR
};

// The process's episode budget: 0 (none) with --until-stopped, else --episodes or `fallback`.
int64_t EpisodeBudget(const ProcFlags& flags, int64_t fallback);

// LoadConfig(config, sets [+ lockstep]); InvalidArgument also for --episodes below 1 (in every
// command a count of episodes to play; --until-stopped is how a process runs without one) or
// given with --until-stopped,
// for lockstep with more than one actor or env, or in throughput mode (lock-step is the
// faithful reference).
Result<proto::RunConfig> LoadProcConfig(const ProcFlags& flags);

// flags.run_id, else config.run_id; InvalidArgument if both are empty.
Result<std::string> RunIdOf(const ProcFlags& flags, const proto::RunConfig& config);

// distributed.cyclone_config as ParticipantOptions::config: the schema's default path
// relative to a working directory that does not have it means the built-in loopback XML.
std::string DdsConfigOf(const proto::RunConfig& config);

// distributed.security as this process's DDS Security options with `identity`.
idl::SecurityOptions SecurityOf(const proto::RunConfig& config, const std::string& identity);

}  // namespace cemrrl::run
