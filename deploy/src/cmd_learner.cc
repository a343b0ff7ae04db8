// `cemrrl learner --config FILE [--set k=v]... --role intrinsic|actor-critic|both
// [--run-id R]`: the learner process(es) of a distributed run (learner::RunLearnerProcess).
// Stops on SIGINT/SIGTERM or after --episodes (default train.episodes) ingested episodes;
// with --role both a signal also writes a checkpoint (learner/checkpointing.h).
#include <spdlog/spdlog.h>

#include <string>

#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/learner/learner_process.h"
#include "cli_util.h"
#include "command.h"
#include "proc_common.h"

namespace cemrrl::deploy {
namespace {

struct LearnerFlags {
  ProcFlags proc;
  std::string role;
};

// The learners' own state in checkpoint form (no actor RNGs: actors are separate processes).
Status SaveLearnerCheckpoint(learner::ActorCriticLearner* ac, learner::IntrinsicLearner* in,
                             const proto::RunConfig& config) {
  learner::TrainerViews v;
  v.ac = ac;
  v.intrinsic = in;
  v.visit_rngs = [ac, in](const learner::RngVisitor& visit) {
    visit("sac", ac->sac().rng());
    visit("ac_replay", &ac->rng());
    visit("intrinsic_replay", &in->rng());
  };
  v.visit_counters = [ac, in](const learner::CounterVisitor& visit) {
    int64_t episodes = ac->counters().episodes, updates = ac->updates();
    visit("episodes", &episodes);
    visit("ac_updates", &updates);
    visit("ac_episodes", &ac->mutable_counters().episodes);
    visit("ac_transitions", &ac->mutable_counters().transitions);
    visit("intrinsic_steps", &in->mutable_counters().steps);
    visit("intrinsic_updates", &in->mutable_counters().updates);
    visit("intrinsic_episodes", &in->mutable_counters().episodes);
  };
  const proto::Checkpoint ck = learner::CaptureCheckpoint(v, config);
  const std::string dir = config.train().checkpoint_dir();
  CEMRRL_RETURN_IF_ERROR(EnsureWritableDir(dir));
  const std::string path = dir + "/learner-latest.ckpt";
  CEMRRL_RETURN_IF_ERROR(idl::WriteCheckpointAtomic(path, ck));
  spdlog::info("checkpoint {} ({} actor-critic updates)", path, ac->updates());
  return OkStatus();
}

Result<learner::LearnerProcessOptions> BuildOptions(const LearnerFlags& f,
                                                    const proto::RunConfig& c) {
  learner::LearnerProcessOptions o;
  CEMRRL_ASSIGN_OR_RETURN(o.role, learner::ParseLearnerRole(f.role));
  CEMRRL_ASSIGN_OR_RETURN(o.train, learner::MakeTrainOptions(c));
  const proto::DistributedConfig& d = c.distributed();
  CEMRRL_ASSIGN_OR_RETURN(o.run_id, RunIdOf(f.proc, c));
  o.domain_id = static_cast<uint32_t>(d.domain_id());
  o.dds_config = DdsConfigOf(c);
  o.throughput = d.mode() == proto::DistributedConfig::THROUGHPUT;
  o.transition_depth = d.transition_queue_depth();
  o.trajectory_depth = d.trajectory_queue_depth();
  o.episodes = f.proc.episodes >= 0 ? f.proc.episodes : c.train().episodes();
  return o;
}

int Run(const LearnerFlags& f) {
  const std::atomic<bool>& stop = InstallStopSignals();
  Result<proto::RunConfig> config = LoadProcConfig(f.proc);
  if (!config.ok()) return ReportError("learner", config.status());
  Result<learner::LearnerProcessOptions> options = BuildOptions(f, *config);
  if (!options.ok()) return ReportError("learner", options.status());
  Status checkpoint_status;
  options->on_exit = [&](learner::ActorCriticLearner* ac, learner::IntrinsicLearner* in) {
    if (!stop.load()) return;  // budget reached: the launcher decides what to keep
    if (ac == nullptr || in == nullptr) {
      spdlog::info("stop: no checkpoint for a single-role learner (needs --role both)");
      return;
    }
    checkpoint_status = SaveLearnerCheckpoint(ac, in, *config);
  };
  const Status st = learner::RunLearnerProcess(*options, stop);
  if (!st.ok()) return ReportError("learner", st);
  return checkpoint_status.ok() ? 0 : ReportError("learner", checkpoint_status);
}

std::function<int()> SetUp(CLI::App* sub) {
  auto f = std::make_shared<LearnerFlags>();
  sub->add_option("--config", f->proc.config, "Run configuration (.pbtxt)")->required();
  sub->add_option("--set", f->proc.sets, "Override a config field: a.b=value (repeatable)");
  sub->add_option("--role", f->role, "intrinsic, actor-critic or both")->required();
  sub->add_option("--run-id", f->proc.run_id, "Run id / DDS partition (default: config run_id)");
  sub->add_option("--episodes", f->proc.episodes,
                  "Stop after ingesting this many episodes (default: train.episodes; 0 = until "
                  "stopped)");
  sub->add_flag("--lockstep", f->proc.lockstep, "Same as --set distributed.lockstep=true");
  return [f] { return Run(*f); };
}

const CommandRegistrar kReg{"learner", "Run learner process(es) of a distributed training run",
                            &SetUp};

}  // namespace
}  // namespace cemrrl::deploy
