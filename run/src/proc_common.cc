#include "cemrrl/run/proc_common.h"

#include <csignal>
#include <filesystem>

#include "cemrrl/idl/config.h"
#include "cemrrl/run/run_config.h"

namespace cemrrl::run {
namespace {

std::atomic<bool> g_stop{false};

void ProcStopSignal(int) { g_stop.store(true); }

}  // namespace

const std::atomic<bool>& InstallStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = ProcStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return g_stop;
}

void RequestStop() { g_stop.store(true); }

int64_t EpisodeBudget(const ProcFlags& f, int64_t fallback) {
  return f.until_stopped ? 0 : f.episodes.value_or(fallback);
}

Result<proto::RunConfig> LoadProcConfig(const ProcFlags& f) {
  if (f.episodes && *f.episodes < 1) {
    return InvalidArgument("--episodes " + std::to_string(*f.episodes) +
                           ": must be >= 1 (--until-stopped runs until a signal stops it)");
  }
  if (f.episodes && f.until_stopped) {
    return InvalidArgument("--episodes and --until-stopped: give one of them");
  }
  std::vector<std::string> sets = f.sets;
  if (f.lockstep) sets.push_back("distributed.lockstep=true");
  if (!f.security.empty()) sets.push_back("distributed.security.dir=" + f.security);
  CEMRRL_ASSIGN_OR_RETURN(proto::RunConfig c, LoadRunConfig(f.config, "", sets));
  const proto::DistributedConfig& d = c.distributed();
  if (d.lockstep() && (d.num_actors() != 1 || d.envs_per_actor() != 1)) {
    return InvalidArgument(f.config + ": field distributed.lockstep needs num_actors = 1 and "
                           "envs_per_actor = 1, got " + std::to_string(d.num_actors()) + " and " +
                           std::to_string(d.envs_per_actor()));
  }
  if (d.lockstep() && d.mode() == proto::DistributedConfig::THROUGHPUT) {
    return InvalidArgument(f.config + ": field distributed.lockstep needs mode FAITHFUL");
  }
  return c;
}

Result<std::string> RunIdOf(const ProcFlags& f, const proto::RunConfig& c) {
  const std::string id = f.run_id.empty() ? c.run_id() : f.run_id;
  if (id.empty()) return InvalidArgument("no run id: give --run-id or set run_id in the config");
  return id;
}

std::string DdsConfigOf(const proto::RunConfig& c) {
  const std::string& path = c.distributed().cyclone_config();
  const std::string schema_default = proto::DistributedConfig().cyclone_config();
  if (path == schema_default && !std::filesystem::exists(path)) return "";  // built-in copy
  return path;
}

idl::SecurityOptions SecurityOf(const proto::RunConfig& c, const std::string& identity) {
  const proto::SecurityConfig& s = c.distributed().security();
  return {s.dir(), identity, s.encrypt()};
}

}  // namespace cemrrl::run
