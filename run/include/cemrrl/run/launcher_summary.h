// <run_dir>/summary.txt: the run's totals as "key=value" lines, for people and for the
// integration tests (tests/deploy/distributed_*_test.cc parse it).
#pragma once

#include <sys/types.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/run/launcher_monitor.h"
#include "cemrrl/run/launcher_plan.h"

namespace cemrrl::run {

struct ProcessRecord {
  std::string name;       // "actor-2"
  std::vector<pid_t> pids;  // every incarnation, first to last
  int restarts = 0;
  int64_t rolled_back = 0;  // learners: ingested episodes their crashes lost (no checkpoint)
};

// What became of the episodes the actors finished (accepted EpisodeStats), per actor:
// produced, ingested by the actor-critic learner (its metrics rows, joined by stream),
// and lost in between; plus what learner restarts rolled back. `known` is false without a
// local learner (its rows are on another host).
struct EpisodeAccount {
  bool known = false;
  struct Stream {
    int64_t produced = 0, ingested = 0, lost = 0;
  };
  std::map<uint32_t, Stream> by_actor;
  // rolled_back: net of `reingested`, the rolled-back episodes the actors resent and the
  // restarted learner ingested again.
  int64_t produced = 0, ingested = 0, lost = 0, rolled_back = 0, reingested = 0;
  int64_t unmatched_learner_rows = 0;  // learner rows without the actor's EpisodeStats
};
EpisodeAccount AccountEpisodes(const MonitorTotals& totals,
                               const std::vector<ProcessRecord>& processes);
// One line for the user: "N of M finished episodes never reached the learner (actor 0: a,
// ...); K more were rolled back by learner restarts", "" when nothing was lost.
std::string DescribeLoss(const EpisodeAccount& account);

// Keys: run_id, stop_reason, exit_code, elapsed_s, episodes, env_steps, successes,
// first_policy_version, max_policy_version (over EpisodeStats), newest_policy_version,
// weights_received, monitor_rejects, learner_rejects, restarts_total, restarts.<name>,
// episodes_produced, episodes_ingested, episodes_lost, episodes_rolled_back (or
// episodes_ingested=unknown), stream.actor<id>.{produced,ingested,lost}, rolled_back.<name>,
// pids.<name> (comma list), episodes.actor<id>, max_version.actor<id>, and per process
// incarnation status.<process_id>.<pid>.{role,steps,updates,policy_version,episodes,
// dropped_episodes,rejects_total,
// rejects.<cause>} from its last Status sample.
Status WriteRunSummary(const LaunchPlan& plan, const RunMonitor& monitor,
                       const std::vector<ProcessRecord>& processes,
                       const std::string& stop_reason, int exit_code);

}  // namespace cemrrl::run
