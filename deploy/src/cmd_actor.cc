// `cemrrl actor --config FILE [--set k=v]... --actor-id N [--run-id R]`: one rollout actor
// process of a distributed run (run::ActorProcess). K = distributed.envs_per_actor envs,
// env k seeded seed + actor_id * K + k; it steps until SIGINT/SIGTERM or its share of
// train.episodes (or --episodes) is done.
#include <cstdlib>
#include <string>

#include "cemrrl/run/actor_process.h"
#include "cemrrl/run/inproc.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/run/util.h"
#include "command.h"
#include "proc_flags.h"
#include "cemrrl/run/run_config.h"

namespace cemrrl::deploy {

using run::DdsConfigOf;
using run::InstallStopSignals;
using run::LoadProcConfig;
using run::ProcFlags;
using run::ReportError;
using run::RunIdOf;
using run::SecurityOf;
using run::kMonitorParticipantEnv;
namespace {

struct ActorFlags {
  ProcFlags proc;
  int actor_id = -1;
};

// This actor's share of the run's episodes: train.episodes split over num_actors.
int64_t EpisodeShare(const proto::RunConfig& c, int actor_id) {
  const int64_t total = c.train().episodes();
  const int64_t n = std::max(1, c.distributed().num_actors());
  return total / n + (actor_id < total % n ? 1 : 0);
}

Result<run::ActorProcessOptions> BuildOptions(const ActorFlags& f) {
  CEMRRL_ASSIGN_OR_RETURN(proto::RunConfig c, LoadProcConfig(f.proc));
  const proto::DistributedConfig& d = c.distributed();
  if (f.actor_id < 0 || f.actor_id >= d.num_actors()) {
    return InvalidArgument("--actor-id " + std::to_string(f.actor_id) + ": expected 0.." +
                           std::to_string(d.num_actors() - 1) + " (distributed.num_actors)");
  }
  CEMRRL_ASSIGN_OR_RETURN(learner::TrainOptions train, learner::MakeTrainOptions(c));
  run::ActorProcessOptions o;
  // The in-process trainer's actor options, widened to K envs of actor `actor_id`; actor 0's
  // env 0 is exactly the in-process actor (same env and noise seeds).
  o.actor = run::MakeActorOptions(train);
  const int k = d.envs_per_actor();
  o.actor.num_envs = k;
  o.actor.actor_id = f.actor_id;
  o.actor.env_seed = train.seed + static_cast<uint64_t>(f.actor_id) * static_cast<uint64_t>(k);
  if (f.actor_id > 0) {
    o.actor.noise_seed = DeriveSeed(o.actor.noise_seed, 1000000 + f.actor_id);
  }
  o.actor.swap_at_step = d.weight_swap() == proto::DistributedConfig::STEP;
  if (o.actor.env_seed + k > sim::kEvalSeedBase) {
    return InvalidArgument("training env seeds reach " + std::to_string(o.actor.env_seed + k) +
                           ", must stay below the test seeds (1e9)");
  }
  CEMRRL_ASSIGN_OR_RETURN(o.run_id, RunIdOf(f.proc, c));
  o.domain_id = static_cast<uint32_t>(d.domain_id());
  o.dds_config = DdsConfigOf(c);
  o.security = SecurityOf(c, "actor");
  o.episodes = run::EpisodeBudget(f.proc, EpisodeShare(c, f.actor_id));
  o.max_policy_lag = d.max_policy_lag();
  o.throughput = d.mode() == proto::DistributedConfig::THROUGHPUT;
  o.lockstep = d.lockstep();
  o.warmup_episodes = train.warmup_episodes;
  o.ac_updates_per_episode = train.ac_updates_per_episode;
  o.transition_depth = d.transition_queue_depth();
  o.resend_window = o.throughput ? 0 : d.resend_window_episodes();
  if (const char* monitor = std::getenv(kMonitorParticipantEnv)) o.monitor_participant = monitor;
  return o;
}

int Run(const ActorFlags& f) {
  const std::atomic<bool>& stop = InstallStopSignals();
  Result<run::ActorProcessOptions> options = BuildOptions(f);
  if (!options.ok()) return ReportError("actor", options.status());
  Result<std::unique_ptr<run::ActorProcess>> process = run::ActorProcess::Create(*options);
  if (!process.ok()) return ReportError("actor", process.status());
  const Status st = (*process)->Run(stop);
  return st.ok() ? 0 : ReportError("actor", st);
}

std::function<int()> SetUp(CLI::App* sub) {
  auto f = std::make_shared<ActorFlags>();
  AddProcFlags(sub, &f->proc,
               "Episodes to play, >= 1 (default: this actor's share of train.episodes)");
  sub->add_option("--actor-id", f->actor_id, "This actor's index, 0..num_actors-1")->required();
  return [f] { return Run(*f); };
}

const CommandRegistrar kReg{"actor", "Run one rollout actor process (distributed training)",
                            &SetUp,
                            "cemrrl actor --config deploy/configs/smoke.pbtxt --actor-id 0 --run-id lab1"};

}  // namespace
}  // namespace cemrrl::deploy
