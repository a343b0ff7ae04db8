// <run_dir>/summary.txt: the run's totals as "key=value" lines, for people and for the
// integration tests (tests/deploy/distributed_*_test.cc parse it).
#pragma once

#include <sys/types.h>

#include <string>
#include <utility>
#include <vector>

#include "cemrrl/base/result.h"
#include "launcher_monitor.h"
#include "launcher_plan.h"

namespace cemrrl::deploy {

struct ProcessRecord {
  std::string name;       // "actor-2"
  std::vector<pid_t> pids;  // every incarnation, first to last
  int restarts = 0;
};

// Keys: run_id, stop_reason, exit_code, elapsed_s, episodes, env_steps, successes,
// first_policy_version, max_policy_version (over EpisodeStats), newest_policy_version,
// weights_received, monitor_rejects, learner_rejects, restarts_total, restarts.<name>,
// pids.<name> (comma list), episodes.actor<id>, max_version.actor<id>, and per process
// incarnation status.<process_id>.<pid>.{role,steps,updates,policy_version,episodes,
// dropped_episodes,rejects_total,
// rejects.<cause>} from its last Status sample.
Status WriteRunSummary(const LaunchPlan& plan, const RunMonitor& monitor,
                       const std::vector<ProcessRecord>& processes,
                       const std::string& stop_reason, int exit_code);

}  // namespace cemrrl::deploy
