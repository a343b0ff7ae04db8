// What the launcher will start, worked out before anything starts (so a bad config or
// option is exit 2 with nothing running): the loaded config, run id and folders, the DDS
// configuration and domain for every process, and each child's command line.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/proto/config.pb.h"
#include "cemrrl/run/launcher.h"

namespace cemrrl::run {

struct ChildSpec {
  std::string name;  // "actor-3", "learner-both", ...; also its log file name
  bool actor = false;
  int actor_id = -1;
  std::vector<std::string> argv;  // argv[0] = the cemrrl binary
};

struct LaunchPlan {
  proto::RunConfig config;  // with the launcher's overrides applied
  std::vector<std::string> overrides;  // --algo's then --set's, as every child gets them
  std::string run_id;
  std::string run_dir, log_dir, checkpoint_dir;
  std::string dds_config;  // absolute file path given to the children and the monitor
  bool write_builtin_dds = false;  // dds_config is the built-in loopback XML, to be written
  uint32_t domain_id = 0;
  // Actor ids of the whole run, every host's (>= config.distributed.num_actors, which is
  // this launch's share): the learners and the monitor refuse ids beyond it.
  int cluster_actors = 0;
  int64_t episodes = 0;           // to play in this launch (the total minus the restored)
  int64_t episodes_restored = 0;  // --resume: episodes in the actor-critic's checkpoint
  std::string resume_intrinsic, resume_ac;  // --resume: the learners' checkpoint files
  bool resumed_in_place = false;  // --resume of a run folder: run_dir is that folder
  int eval_episodes = 0;
  std::string security_dir;         // absolute; "" = DDS Security off
  bool make_security = false;       // --security auto: PrepareRunDir makes security_dir
  std::vector<std::string> child_env;  // "CYCLONEDDS_URI=file://...", "CEMRRL_DDS_CONFIG=..."
  std::vector<ChildSpec> learners, actors;
};

// "<base>-<UTC yyyymmdd-hhmmss>-<pid>": unique per launch on one host.
std::string DefaultRunId(const std::string& base);

// Loads the config (LoadRunConfig errors as they are: a bad field, value or scenario string)
// and builds the plan. InvalidArgument for bad options (naming the flag), NotFound for a
// missing DDS configuration file.
Result<LaunchPlan> MakeLaunchPlan(const LaunchOptions& options);

// Creates run_dir/logs and writes run_dir/config.pbtxt (the resolved configuration) and
// run.txt (run_folder.h); a run resumed in place drops metrics rows past its checkpoint.
Status PrepareRunDir(const LaunchPlan& plan);

}  // namespace cemrrl::run
