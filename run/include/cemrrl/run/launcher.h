// The distributed `cemrrl train` (docs/architecture.md §2): starts the learner and K actor processes
// of one run on this host over DDS, supervises them (a crashed actor is restarted with the
// same id), shows one progress line from EpisodeStats + Status, writes
// <runs_dir>/<run>/{metrics.csv,status.csv,summary.txt,logs/}, stops at the configured
// episode count or on SIGINT/SIGTERM, and ends with the evaluation table.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace cemrrl::run {

enum class LearnerLayout {
  kBoth,   // one `cemrrl learner --role both` process (default)
  kSplit,  // `--role intrinsic` and `--role actor-critic` processes
  kNone,   // start no learner (multi-host: the learners run on another host)
};

struct LaunchOptions {
  std::string config_path;             // .pbtxt (required)
  std::string algo;                    // --algo name ("" = the config's); before `overrides`
  std::vector<std::string> overrides;  // "a.b=value", forwarded to every child too
  std::string run_id;                  // "" = <config.run_id>-<UTC yyyymmdd-hhmmss>
  std::string runs_dir = "runs";       // the run's files go to <runs_dir>/<run_id>/
  std::string dds_config;              // "" = config.distributed.cyclone_config
  // DDS Security folder for every process ("" = config.distributed.security.dir); "auto" =
  // a throwaway one made in <run_dir>/security (kept and reused by a relaunch of the run).
  std::string security;
  // Counts and ids left unset take the config's value; a negative one given is refused
  // (MakeLaunchPlan), never silently replaced by the config's.
  std::optional<int> domain_id;        // unset = config.distributed.domain_id
  std::optional<int> num_actors;       // unset = config.distributed.num_actors; 0 = none
  int first_actor_id = 0;              // actor ids first_actor_id .. +num_actors-1
  LearnerLayout learners = LearnerLayout::kBoth;
  std::optional<long long> episodes;    // unset = config.train.episodes
  double max_seconds = 0;              // > 0: stop after this wall time (safety net)
  int max_restarts = 5;                // per actor id; one more crash ends the run (exit 1)
  std::optional<int> eval_episodes;    // unset = config.eval.episodes; 0 = no evaluation
  int keep_checkpoints = 5;            // numbered learner checkpoints kept (0 = all)
  // A previous run folder or its checkpoints/ (or a checkpoint file): the learners resume
  // from its newest checkpoint(s); `episodes` stays the total, counted from the restored one.
  std::string resume;
  std::string self_exe = "/proc/self/exe";  // the `cemrrl` binary the children run
  std::string command = "train";  // the subcommand, for "cemrrl <command>: ..." error lines
};

// Runs the whole distributed training; returns the exit code: 0 done (episodes reached or
// stopped by a signal), 1 runtime failure (a learner died, an actor crashed too often,
// DDS failure), 2 bad configuration / options (nothing started).
int RunDistributedTrain(const LaunchOptions& options);

}  // namespace cemrrl::run
