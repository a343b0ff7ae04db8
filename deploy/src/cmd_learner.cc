// `cemrrl learner --config FILE [--set k=v]... --role intrinsic|actor-critic|both
// [--run-id R] [--resume FILE|DIR]`: the learner process(es) of a distributed run
// (run::RunLearnerProcess). Stops on SIGINT/SIGTERM or after --episodes (default
// train.episodes) ingested episodes. Every role checkpoints its own part (learner/
// learner_checkpoint.h) every train.checkpoint_every_episodes and when a signal stops it;
// --resume restores that part (networks, Adam, counters: the policy version continues).
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

#include <chrono>
#include <functional>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/learner/learner_checkpoint.h"
#include "cemrrl/run/learner_process.h"
#include "cemrrl/run/learner_streams.h"
#include "cemrrl/run/util.h"
#include "command.h"
#include "proc_flags.h"
#include "cemrrl/run/run_config.h"

namespace cemrrl::deploy {

using run::CheckKeepCheckpoints;
using run::DdsConfigOf;
using run::EnsureWritableDir;
using run::InstallStopSignals;
using run::LoadProcConfig;
using run::ProcFlags;
using run::ReportError;
using run::RequestStop;
using run::RunIdOf;
using run::SecurityOf;
namespace {

struct LearnerFlags {
  ProcFlags proc;
  std::string role;
  std::string resume;
  std::string metrics;  // --metrics: the actor-critic role's per-episode rows
  int keep = 5;         // numbered files per prefix besides <prefix>-latest (0 = all)
};

// The final checkpoint of the role(s) run (no actor RNGs: actors are separate processes).
Status SaveFinalCheckpoint(learner::ActorCriticLearner* ac, learner::IntrinsicLearner* in,
                           const proto::RunConfig& config, int keep) {
  const proto::Checkpoint ck = learner::CaptureLearnerCheckpoint(ac, in, config);
  const std::string dir = config.train().checkpoint_dir();
  CEMRRL_RETURN_IF_ERROR(EnsureWritableDir(dir));
  const std::string prefix = learner::CheckpointPrefix(in != nullptr, ac != nullptr);
  const int64_t episodes = learner::CheckpointCounter(ck, "episodes");
  CEMRRL_RETURN_IF_ERROR(
      learner::WriteLearnerCheckpoint(dir, prefix, episodes, ck, keep));
  spdlog::info("checkpoint {}/{}-latest.ckpt ({} episodes, policy version {})", dir, prefix,
               episodes, learner::CheckpointCounter(ck, "ac_updates"));
  return OkStatus();
}

// Past the final checkpoint only DDS teardown is left, and Cyclone 0.10's dds_delete waits
// for its receive thread, which keeps retrying the delivery to our full transition reader
// for as long as actors still write to us (a learner stopped by someone else mid-run). The launcher restarts a learner once it has exited, so it must
// exit: after `limit`, leave without the teardown, with the exit code it would have had.
// `exit_code` is what the normal return would give: a failed write (a full disk) is exit 2
// either way, which the launcher does not restart (it would only fail again).
void ExitWithin(std::chrono::seconds limit, std::function<int()> exit_code) {
  std::thread([limit, exit_code = std::move(exit_code)] {
    std::this_thread::sleep_for(limit);
    spdlog::warn("DDS teardown still running after {} s: exiting without it", limit.count());
    spdlog::default_logger()->flush();
    std::_Exit(exit_code());
  }).detach();
}

// --resume FILE|DIR: the checkpoint for this role, read and checked before DDS starts.
Result<proto::Checkpoint> LoadResume(const std::string& resume, run::LearnerRole role,
                                     std::string* path) {
  const bool in = role != run::LearnerRole::kActorCritic;
  const bool ac = role != run::LearnerRole::kIntrinsic;
  Result<std::string> found = learner::FindLearnerCheckpoint(resume, in, ac);
  if (!found.ok()) return Status(found.status().code(), "--resume: " + found.status().message());
  *path = *found;
  Result<proto::Checkpoint> ck = idl::ReadCheckpoint(*path);
  if (!ck.ok()) return Status(ck.status().code(), "--resume: " + ck.status().message());
  if ((in && !learner::HasIntrinsicPart(*ck)) || (ac && !learner::HasActorCriticPart(*ck))) {
    return FailedPrecondition("--resume '" + *path + "': checkpoint of role '" + ck->role() +
                              "' lacks the part of --role " +
                              (in && ac ? "both" : in ? "intrinsic" : "actor-critic"));
  }
  return ck;
}

Result<run::LearnerProcessOptions> BuildOptions(const LearnerFlags& f,
                                                    const proto::RunConfig& c) {
  run::LearnerProcessOptions o;
  CEMRRL_ASSIGN_OR_RETURN(o.role, run::ParseLearnerRole(f.role));
  CEMRRL_ASSIGN_OR_RETURN(o.train, learner::MakeTrainOptions(c));
  const proto::DistributedConfig& d = c.distributed();
  CEMRRL_ASSIGN_OR_RETURN(o.run_id, RunIdOf(f.proc, c));
  o.domain_id = static_cast<uint32_t>(d.domain_id());
  o.dds_config = DdsConfigOf(c);
  o.security = SecurityOf(c, "learner");
  // Discovery of a live run: ~0.1 s on loopback, longer behind the security handshake.
  o.guard_quiet = std::chrono::milliseconds(o.security.enabled() ? 1500 : 500);
  o.throughput = d.mode() == proto::DistributedConfig::THROUGHPUT;
  o.transition_depth = d.transition_queue_depth();
  o.trajectory_depth = d.trajectory_queue_depth();
  o.resend_window = d.resend_window_episodes();
  o.episodes = run::EpisodeBudget(f.proc, c.train().episodes());
  o.metrics_path = f.metrics;
  return o;
}

int Run(const LearnerFlags& f) {
  const std::atomic<bool>& stop = InstallStopSignals();
  Result<proto::RunConfig> config = LoadProcConfig(f.proc);
  if (!config.ok()) return ReportError("learner", config.status());
  if (Status st = CheckKeepCheckpoints(f.keep); !st.ok()) return ReportError("learner", st);
  Result<run::LearnerProcessOptions> options = BuildOptions(f, *config);
  if (!options.ok()) return ReportError("learner", options.status());
  std::string resume_path;
  std::unique_ptr<proto::Checkpoint> resume;
  if (!f.resume.empty()) {
    Result<proto::Checkpoint> ck = LoadResume(f.resume, options->role, &resume_path);
    if (!ck.ok()) return ReportError("learner", ck.status());
    resume = std::make_unique<proto::Checkpoint>(std::move(ck).value());
  }
  options->on_start = [&](learner::ActorCriticLearner* ac, learner::IntrinsicLearner* in) {
    if (!resume) return OkStatus();
    const Status st = learner::RestoreLearnerCheckpoint(*resume, ac, in);
    if (!st.ok()) return Status(st.code(), "--resume '" + resume_path + "': " + st.message());
    spdlog::info("resumed {} (role {}): {} episodes{}", resume_path, resume->role(),
                 learner::CheckpointCounter(*resume, "episodes"),
                 ac ? fmt::format(", policy version {}", ac->updates()) : std::string());
    resume.reset();  // a replay-sized message
    return OkStatus();
  };
  const bool run_in = options->role != run::LearnerRole::kActorCritic;
  const bool run_ac = options->role != run::LearnerRole::kIntrinsic;
  learner::PeriodicCheckpointer periodic(*config, config->train().checkpoint_dir(),
                                         config->train().checkpoint_every_episodes(), run_in,
                                         run_ac, f.keep);
  options->at_safe_point = [&](learner::ActorCriticLearner* ac, learner::IntrinsicLearner* in) {
    if (ac) periodic.OnActorCritic(ac);
    if (in) periodic.OnIntrinsic(in);
    if (!periodic.status().ok()) RequestStop();  // a full disk does not heal: say so, stop
  };
  if (config->train().checkpoint_every_episodes() > 0) {
    options->checkpointed_marks = [&] { return periodic.written_marks(); };
  }
  Status checkpoint_status;
  const auto exit_code = [&] {
    if (!periodic.status().ok()) return ReportError("learner", periodic.status());
    return checkpoint_status.ok() ? 0 : ReportError("learner", checkpoint_status);
  };
  options->on_exit = [&](learner::ActorCriticLearner* ac, learner::IntrinsicLearner* in,
                         bool actors_writing) {
    // Budget reached: the launcher decides what to keep; diverged: keep the last good one.
    if (stop.load() && (ac == nullptr || ac->health().ok())) {
      checkpoint_status = SaveFinalCheckpoint(ac, in, *config, f.keep);
    }
    if (actors_writing && stop.load()) {  // a signal; a failing role returns its error
      // Stopped mid-run. The teardown would hang on our full transition reader, and after
      // a half-done one the actors' writers stayed matched to our reader for 30 s and more
      // (fault_suite.sh, stray SIGTERM), so their resend to our successor never went out.
      // Gone without a word, we are to them a process that died (kill -9, which recovers):
      // its lease runs out and they resend what our successor has not acknowledged.
      spdlog::warn("stopped while actors still write to us: leaving without the DDS "
                   "teardown; they notice when our lease runs out");
      spdlog::default_logger()->flush();
      std::fflush(nullptr);
      std::_Exit(exit_code());
    }
    ExitWithin(std::chrono::seconds(2), exit_code);
  };
  // The whole cluster's ids (a multi-host run sets distributed.num_actors for every host).
  const run::StreamRange streams{
      static_cast<uint32_t>(config->distributed().num_actors()),
      static_cast<uint32_t>(config->distributed().envs_per_actor())};
  const Status st = run::RunLearnerProcess(*options, streams, stop);
  if (!st.ok()) return ReportError("learner", st);
  return exit_code();
}

std::function<int()> SetUp(CLI::App* sub) {
  auto f = std::make_shared<LearnerFlags>();
  AddProcFlags(sub, &f->proc,
               "Stop after ingesting this many episodes, >= 1 (default: train.episodes)");
  sub->add_option("--role", f->role, "intrinsic, actor-critic or both")->required();
  sub->add_option("--resume", f->resume,
                  "Restore this role's part from a checkpoint file, or the newest fitting one "
                  "in a folder (checkpoints/ or a run folder)");
  sub->add_option("--keep-checkpoints", f->keep,
                  "Numbered checkpoints kept per role besides the -latest one (0 = all)")
      ->capture_default_str();
  sub->add_option("--metrics", f->metrics,
                  "Append a metrics.csv row per ingested episode (losses, temperatures, r_int "
                  "terms; role actor-critic or both) to this file");
  return [f] { return Run(*f); };
}

const CommandRegistrar kReg{"learner", "Run learner process(es) of a distributed training run",
                            &SetUp,
                            "cemrrl learner --config deploy/configs/smoke.pbtxt --role both --run-id lab1"};

}  // namespace
}  // namespace cemrrl::deploy
