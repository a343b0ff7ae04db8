// The launcher's view of a run over DDS: it subscribes to EpisodeStats, Status and
// PolicyWeights of one run id, validates them, keeps the totals behind the progress line
// and the summary, and appends every status to status.csv and every episode to metrics.csv:
// the actor-critic learner's row of it (learner_metrics.csv: losses, r_int terms, β, α)
// joined with the actor's EpisodeStats (nav_time, afe), so a distributed metrics.csv has
// the columns of `train --inproc`'s (learner/metrics_csv.h).
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/messages.h"
#include "cemrrl/idl/security.h"
#include "cemrrl/idl/validate.h"

namespace cemrrl::run {

struct MonitorOptions {
  std::string run_id;
  uint32_t domain_id = 0;
  std::string dds_config;  // as idl::ParticipantOptions::config
  std::string run_dir;     // metrics.csv and status.csv go here (appended: a resumed run)
  // The actor-critic learner's per-episode rows, read as they are appended from its size at
  // Create on; "" (no local learner): metrics.csv rows from EpisodeStats alone.
  std::string learner_metrics;
  int64_t first_episode = 0;  // metrics.csv numbering (a resumed run continues it)
  idl::ExpectedLayout layout;  // run id, accepted architectures, parameter counts
  idl::SecurityOptions security;  // identity "monitor" (read-only grant)
  // Before the CSV files are opened: a live process of the run that this launch clashes
  // with (idl/run_guard.h) makes Create fail with kFailedPrecondition. Empty: no check.
  std::function<bool(const idl::StatusMsg&)> conflicts;
  std::chrono::milliseconds guard_window{2500};
  std::chrono::milliseconds guard_quiet{1000};
};

struct MonitorTotals {
  int64_t episodes = 0;   // accepted EpisodeStats
  int64_t env_steps = 0;  // sum of their steps
  int64_t successes = 0;
  std::map<uint32_t, int64_t> episodes_by_actor;
  // With the learner's rows joined (MonitorOptions::learner_metrics): episodes of each actor
  // the actor-critic learner ingested, and its rows without an EpisodeStats (FinishMetrics).
  bool joined = false;
  std::map<uint32_t, int64_t> ingested_by_actor;
  int64_t learner_rows_unmatched = 0;
  int64_t learner_rows = 0;  // complete rows read from the learner's file so far
  // Rows of episodes a learner restart rolled back (MarkRolledBack) that came again: the
  // actors resent them and the restored learner ingested them, so they are not lost.
  int64_t reingested = 0;
  std::map<uint32_t, uint64_t> max_version_by_actor;  // newest version an actor acted with
  uint64_t first_version = 0, max_stats_version = 0;  // over EpisodeStats
  uint64_t newest_version = 0;  // newest known published version (weights or learner status)
  int64_t weights_received = 0;
  std::deque<bool> last_success;  // last 100 episodes
  std::deque<uint64_t> last_lag;  // newest_version - episode version, last 100
  idl::RejectCounters own_rejects;  // samples this monitor dropped
};

class RunMonitor {
 public:
  // Joins the domain and opens the CSV files (truncated). kInternal / kInvalidArgument from DDS
  // or an unwritable run_dir.
  static Result<std::unique_ptr<RunMonitor>> Create(const MonitorOptions& options);
  ~RunMonitor();

  // Waits up to `wait` for EpisodeStats, then takes whatever Status / PolicyWeights arrived.
  Status Poll(std::chrono::milliseconds wait);
  // Once the learners stopped: joins their last rows, then writes the episodes still without
  // one (dropped by a learner, or a learner on another host) from EpisodeStats alone.
  void FinishMetrics();
  // At a learner restart from a checkpoint of `restored` episodes: the rows its dead instance
  // wrote from there on are rolled back; if they come again (resent), they count as
  // reingested, not as rows without an EpisodeStats, and are not joined twice.
  void MarkRolledBack(int64_t restored);

  const MonitorTotals& totals() const { return totals_; }
  // The GUID of the monitor's DDS participant: the launcher's actors wait for its
  // EpisodeStats reader before their first episode (kMonitorParticipantEnv).
  std::string participant_guid() const;
  // Last status of every process incarnation, keyed by (process_id, pid).
  const std::map<std::pair<std::string, uint32_t>, idl::StatusMsg>& statuses() const {
    return statuses_;
  }
  // The newest valid weights received (nullopt before the first).
  const std::optional<idl::PolicyWeightsMsg>& latest_weights() const { return weights_; }
  // Sum over learner processes (role starting with "learner") of their latest reject total.
  uint64_t learner_rejects() const;
  // Rolling episodes/s and env steps/s over the last ~10 s.
  double episodes_per_s() const;
  double steps_per_s() const;
  double elapsed_seconds() const;

 private:
  struct Impl;
  explicit RunMonitor(std::unique_ptr<Impl> impl);
  void OnEpisode(const idl::EpisodeStatsMsg& msg);
  void OnStatus(const idl::StatusMsg& msg);
  void OnWeights(idl::PolicyWeightsMsg&& msg);
  void ReadLearnerRows();

  // Process incarnations whose last status is kept (statuses()).
  static constexpr size_t kMaxIncarnations = 4096;

  std::unique_ptr<Impl> impl_;
  bool warned_incarnations_ = false;
  MonitorTotals totals_;
  std::map<std::pair<std::string, uint32_t>, idl::StatusMsg> statuses_;
  std::optional<idl::PolicyWeightsMsg> weights_;
};

}  // namespace cemrrl::run
