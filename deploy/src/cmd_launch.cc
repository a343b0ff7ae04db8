// `cemrrl launch`: the distributed training run (the same as `cemrrl train` without
// --inproc): learner + K actor processes over DDS, supervised, one progress line, metrics,
// evaluation table at the end. See launcher.h.
#include <map>
#include <memory>

#include "command.h"
#include "cemrrl/run/launcher.h"
#include "launcher_flags.h"
#include "cemrrl/run/run_config.h"

namespace cemrrl::deploy {

using run::AlgoHelp;
using run::LaunchOptions;
using run::LearnerLayout;
using run::RunDistributedTrain;
using run::kSetHelp;

void AddLaunchFlags(CLI::App* sub, LaunchOptions* o, bool with_config_and_set) {
  if (with_config_and_set) {
    sub->add_option("--config", o->config_path, "Run configuration (.pbtxt)")->required();
    sub->add_option("--set", o->overrides, kSetHelp);
    sub->add_option("--algo", o->algo, AlgoHelp());
    sub->add_option("--episodes", o->episodes, "Stop after this many episodes (default "
                                               "train.episodes)");
    // `train` has its own --resume (a checkpoint for --inproc, this folder otherwise).
    sub->add_option("--resume", o->resume,
                    "Continue a run: its folder or checkpoints/ (the learners' newest "
                    "checkpoints; --episodes counts from the restored episodes)");
  }
  sub->add_option("--run-id", o->run_id, "Run id (DDS partition, folder name); default "
                                         "<config run_id>-<UTC time>-<pid>");
  sub->add_option("--runs-dir", o->runs_dir, "Parent folder of the run's files")
      ->capture_default_str();
  sub->add_option("--dds-config", o->dds_config,
                  "Cyclone XML for every process (default: $CEMRRL_DDS_CONFIG, else "
                  "distributed.cyclone_config, else the built-in loopback XML)");
  sub->add_option("--security", o->security,
                  "DDS Security folder for every process (cemrrl security init), or 'auto' "
                  "for a throwaway one in the run folder (default distributed.security.dir)");
  sub->add_option("--domain", o->domain_id, "DDS domain id (default distributed.domain_id)");
  sub->add_option("--actors", o->num_actors,
                  "Actor processes to start (default distributed.num_actors; 0 = none)");
  sub->add_option("--first-actor-id", o->first_actor_id,
                  "Id of the first actor (multi-host: give each host its own range)")
      ->capture_default_str();
  // A string option, not a CheckedTransformer onto the enum: that one's --help shows the
  // enum's integer values.
  static const std::map<std::string, LearnerLayout> kLayouts = {
      {"both", LearnerLayout::kBoth}, {"split", LearnerLayout::kSplit},
      {"none", LearnerLayout::kNone}};
  sub->add_option_function<std::string>(
         "--learners", [o](const std::string& v) { o->learners = kLayouts.at(v); },
         "Learner processes: both (one process, --role both, the default), split (intrinsic + "
         "actor-critic), none (they run elsewhere)")
      ->transform(CLI::IsMember({"both", "split", "none"}, CLI::ignore_case));
  sub->add_option("--max-seconds", o->max_seconds, "Stop after this wall time (0 = no limit)")
      ->capture_default_str();
  sub->add_option("--max-restarts", o->max_restarts, "Restarts allowed per actor id")
      ->capture_default_str();
  sub->add_option("--eval-episodes", o->eval_episodes,
                  "Final evaluation episodes per pedestrian count (default eval.episodes; 0 = "
                  "none)");
}

namespace {

std::function<int()> SetUp(CLI::App* sub) {
  auto o = std::make_shared<LaunchOptions>();
  o->command = "launch";
  AddLaunchFlags(sub, o.get());
  return [o] { return RunDistributedTrain(*o); };
}

const CommandRegistrar kReg{"launch",
                            "Distributed training: learner + actor processes over DDS "
                            "(= train without --inproc)",
                            &SetUp,
                            "cemrrl launch --config deploy/configs/default.pbtxt --actors 4"};

}  // namespace
}  // namespace cemrrl::deploy
