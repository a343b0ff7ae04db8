// `cemrrl train --inproc`: Algorithm 1 in one process (run::InProcessTrainer) with a
// live progress line, atomic checkpoints every N episodes and on SIGINT/SIGTERM, --resume
// from a checkpoint, and the same run folder as the distributed run (run_folder.h):
// config.pbtxt, run.txt, metrics.csv, checkpoints/, summary.txt, eval.md. Without --inproc
// the launcher (launcher.h) runs it over DDS. --seeds runs one child `train` per seed
// (train_seeds.h).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/base/logging.h"
#include "cemrrl/idl/config.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/run/inproc.h"
#include "cemrrl/learner/metrics_csv.h"
#include "cemrrl/run/util.h"
#include "command.h"
#include "cemrrl/run/launcher.h"
#include "launcher_flags.h"
#include "cemrrl/run/launcher_plan.h"
#include "cemrrl/run/run_config.h"
#include "cemrrl/run/run_folder.h"
#include "cemrrl/run/train_metrics.h"
#include "cemrrl/run/train_seeds.h"
#include "cemrrl/run/train_validation.h"

namespace cemrrl::deploy {

using run::AlgoHelp;
using run::CheckKeepCheckpoints;
using run::CheckNewRunFolder;
using run::CheckRunnable;
using run::CheckpointValidator;
using run::DefaultRunId;
using run::EnsureWritableDir;
using run::EvaluateIntoRunFolder;
using run::LaunchOptions;
using run::LoadRunConfig;
using run::ParseSeedList;
using run::ProgressLine;
using run::ReportError;
using run::RunDistributedTrain;
using run::RunFolderOf;
using run::RunOverrides;
using run::RunSeeds;
using run::SeedRun;
using run::SeedRunFolder;
using run::SeedsPlan;
using run::TrainWindow;
using run::WriteResolvedConfig;
using run::WriteRunInfo;
using run::WriteTextFile;
using run::kSetHelp;
namespace {

struct TrainFlags {
  bool inproc = false;
  LaunchOptions launch;  // the distributed run's own flags (without --inproc)
  std::string config;
  std::vector<std::string> sets;
  std::string algo;
  std::optional<int64_t> episodes;  // unset: config train.episodes
  std::string resume;
  std::string out;
  std::optional<int64_t> checkpoint_every;  // unset: config train.checkpoint_every_episodes
  int keep = 5;                   // numbered checkpoints kept (latest.ckpt always)
  std::string seeds;              // "1,2,3": one run per seed (train_seeds.h)
  int parallel = 1;               // seeds trained at once
};

// The run's config: the file (or, with --resume and no --config, the checkpoint's) with
// --algo and then --set applied; validated.
Result<proto::RunConfig> BuildConfig(const TrainFlags& f, const proto::Checkpoint* resume) {
  if (!f.config.empty()) return LoadRunConfig(f.config, f.algo, f.sets);
  if (!resume) return InvalidArgument("--config FILE is required (or --resume CKPT)");
  CEMRRL_ASSIGN_OR_RETURN(std::vector<std::string> overrides, RunOverrides(f.algo, f.sets));
  proto::RunConfig config = resume->config();
  for (const std::string& o : overrides) CEMRRL_RETURN_IF_ERROR(idl::ApplyOverride(&config, o));
  CEMRRL_RETURN_IF_ERROR(idl::ValidateConfig(config, f.resume + " (embedded config)"));
  CEMRRL_RETURN_IF_ERROR(CheckRunnable(config));
  return config;
}

std::atomic<run::InProcessTrainer*> g_trainer{nullptr};

void OnTrainStopSignal(int) {  // internal linkage: no clash with other commands
  // Only an atomic store: RequestStop is signal-safe; the loop checkpoints and exits.
  if (run::InProcessTrainer* t = g_trainer.load()) t->RequestStop();
}

struct RunPaths {
  std::string dir, metrics, checkpoint_dir;
};

// --out; else, resuming, the checkpoint's own run folder (the run continues there); else a
// new <runs-dir>/<run id> as the distributed run names it.
RunPaths PathsFor(const TrainFlags& f, const proto::RunConfig& c) {
  std::string dir = f.out;
  if (dir.empty() && !f.resume.empty()) dir = RunFolderOf(f.resume);
  if (dir.empty()) {
    dir = f.launch.runs_dir + "/" +
          (f.launch.run_id.empty() ? DefaultRunId(c.run_id()) : f.launch.run_id);
  }
  return {dir, dir + "/metrics.csv", dir + "/checkpoints"};
}

// What summary.txt reports, with the same keys as the distributed run's where they mean
// the same.
struct RunTally {
  int64_t episodes = 0, successes = 0;
  int64_t first_version = -1, last_version = 0;
  std::string stop_reason;
};

Status WriteSummary(const RunPaths& paths, const proto::RunConfig& c,
                    const run::InProcessTrainer& t, const RunTally& tally, int exit_code,
                    double elapsed_s) {
  std::string o = "run_id=" + c.run_id() + "\nmode=inproc\nstop_reason=" + tally.stop_reason +
                  "\nexit_code=" + std::to_string(exit_code) +
                  "\nelapsed_s=" + std::to_string(elapsed_s) +
                  "\nepisodes=" + std::to_string(tally.episodes) +
                  "\nepisodes_total=" + std::to_string(t.counters().episodes) +
                  "\nenv_steps_total=" + std::to_string(t.counters().env_steps) +
                  "\nsuccesses=" + std::to_string(tally.successes) +
                  "\nfirst_policy_version=" + std::to_string(std::max<int64_t>(0, tally.first_version)) +
                  "\nmax_policy_version=" + std::to_string(tally.last_version) + "\n";
  return WriteTextFile(paths.dir + "/summary.txt", o);
}

// Deletes all but the newest `keep` ckpt-<episodes>.ckpt files of `dir` (a paper-size
// checkpoint is ~10 MB of networks plus, with train.checkpoint_replay, up to ~1 GB of
// replays; 80 of them would fill a disk for nothing).
void PruneCheckpoints(const std::string& dir, int keep) {
  std::vector<std::pair<int64_t, std::filesystem::path>> found;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("ckpt-", 0) != 0 || e.path().extension() != ".ckpt") continue;
    found.emplace_back(std::atoll(name.c_str() + 5), e.path());
  }
  std::sort(found.begin(), found.end());
  for (size_t i = 0; i + keep < found.size(); ++i) std::filesystem::remove(found[i].second, ec);
}

// Returns the numbered file written.
Result<std::string> SaveCheckpoint(run::InProcessTrainer& t, const proto::RunConfig& c,
                                   const std::string& dir, int keep) {
  const proto::Checkpoint ck = learner::CaptureCheckpoint(learner::ViewsOf(t), c);
  const std::string numbered =
      dir + "/ckpt-" + std::to_string(t.counters().episodes) + ".ckpt";
  CEMRRL_RETURN_IF_ERROR(idl::WriteCheckpointAtomic(numbered, ck));
  // latest.ckpt: a hard link to the numbered file, swapped in by rename (atomic, and no
  // second serialization + fsync of a replay-sized file); a full write where links fail.
  const std::string latest = dir + "/latest.ckpt", tmp = latest + ".tmp";
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  std::filesystem::create_hard_link(numbered, tmp, ec);
  if (!ec) std::filesystem::rename(tmp, latest, ec);
  if (ec) CEMRRL_RETURN_IF_ERROR(idl::WriteCheckpointAtomic(latest, ck));
  if (keep > 0) PruneCheckpoints(dir, keep);
  spdlog::info("checkpoint {} (episode {})", numbered, t.counters().episodes);
  return numbered;
}

// Runs until `total` episodes are done or a stop signal, checkpointing between chunks.
Status TrainLoop(run::InProcessTrainer& t, const proto::RunConfig& c, int64_t total,
                 int64_t every, int keep, const RunPaths& paths,
                 std::optional<CheckpointValidator>& validator, RunTally* tally) {
  CEMRRL_ASSIGN_OR_RETURN(std::unique_ptr<learner::MetricsCsv> csv,
                          learner::MetricsCsv::Open(paths.metrics));
  auto checkpoint = [&]() -> Status {
    CEMRRL_ASSIGN_OR_RETURN(std::string file,
                            SaveCheckpoint(t, c, paths.checkpoint_dir, keep));
    return validator ? validator->Validate(t, file) : OkStatus();
  };
  TrainWindow window;
  ProgressLine progress;
  const int64_t start = t.counters().episodes;
  auto on_episode = [&](const learner::EpisodeReport& r) {
    learner::EpisodeOrigin origin;
    origin.wall_seconds = progress.elapsed_seconds();
    origin.actor_episode = static_cast<uint64_t>(r.episode);
    csv->Append(r, origin);
    if (!csv->status().ok()) t.RequestStop();  // its record is lost from here: stop, say so
    ++tally->episodes;
    tally->successes += r.outcome == sim::Outcome::kSuccess;
    if (tally->first_version < 0) tally->first_version = r.policy_version;
    tally->last_version = std::max(tally->last_version, r.policy_version);
    window.Add(r);
    const double rate = (r.episode + 1 - start) / std::max(progress.elapsed_seconds(), 1e-9);
    progress.Update(window.Line(total, rate));
  };
  while (t.counters().episodes < total && !t.stop_requested()) {
    const int64_t done = t.counters().episodes;
    const int64_t chunk = every > 0 ? every - done % every : total - done;
    t.Run(std::min(chunk, total - done), on_episode);
    if (!t.health().ok()) {
      progress.Finish();
      tally->stop_reason = "diverged";
      return FailedPrecondition(t.health().message() + "; nothing checkpointed after it (" +
                                paths.checkpoint_dir + " keeps the last good checkpoint)");
    }
    if (every > 0 && t.counters().episodes % every == 0 && t.counters().episodes < total) {
      CEMRRL_RETURN_IF_ERROR(checkpoint());
    }
  }
  progress.Finish();
  if (!csv->status().ok()) {
    tally->stop_reason = "metrics not written";
    // Training itself is still good: keep it if the disk takes it, then fail on the metrics.
    if (Status st = checkpoint(); !st.ok()) spdlog::error("{}", st.message());
    return csv->status();
  }
  if (t.stop_requested()) spdlog::info("stop requested: final checkpoint");
  tally->stop_reason = t.stop_requested() ? "stopped by a signal"
                                          : "reached " + std::to_string(total) + " episodes";
  return checkpoint();
}

// Without --inproc: the launcher (learners + actor processes over DDS), same config flags.
int RunDistributed(const TrainFlags& f) {
  if (!f.out.empty() || f.checkpoint_every.has_value()) {
    return ReportError("train", InvalidArgument("--out and --checkpoint-every are --inproc "
                                                "flags; the distributed run writes "
                                                "runs/<run id>/ (see --runs-dir)"));
  }
  if (f.config.empty()) return ReportError("train", InvalidArgument("--config is required"));
  if (Status st = CheckKeepCheckpoints(f.keep); !st.ok()) return ReportError("train", st);
  LaunchOptions o = f.launch;
  o.keep_checkpoints = f.keep;
  o.config_path = f.config;
  o.algo = f.algo;
  o.overrides = f.sets;
  if (f.episodes) o.episodes = *f.episodes;  // the launcher refuses a negative one
  o.resume = f.resume;  // a run folder / checkpoints folder (launcher_plan.cc)
  return RunDistributedTrain(o);
}

int Run(const TrainFlags& f) {
  if (!f.inproc) return RunDistributed(f);
  // A count of episodes to play, as in every command: 0 or less is a typo, never "use the
  // config's value" nor "train nothing".
  if (f.episodes && *f.episodes < 1) {
    return ReportError("train", InvalidArgument("--episodes " + std::to_string(*f.episodes) +
                                                ": must be >= 1"));
  }
  if (f.checkpoint_every && *f.checkpoint_every < 0) {
    return ReportError("train", InvalidArgument("--checkpoint-every " +
                                                std::to_string(*f.checkpoint_every) +
                                                ": must be >= 0 (0 = only at the end)"));
  }
  if (f.launch.eval_episodes && *f.launch.eval_episodes < 0) {
    return ReportError("train", InvalidArgument("--eval-episodes " +
                                                std::to_string(*f.launch.eval_episodes) +
                                                ": must be >= 0 (0 = no evaluation)"));
  }
  if (Status st = CheckKeepCheckpoints(f.keep); !st.ok()) return ReportError("train", st);
  std::unique_ptr<proto::Checkpoint> resume;
  if (!f.resume.empty()) {
    // A run folder or its checkpoints/ stands for its latest.ckpt, as the distributed
    // --resume takes a folder.
    std::string file = f.resume;
    std::error_code ec;
    if (std::filesystem::is_directory(file, ec)) {
      const std::filesystem::path d(file);
      file = (std::filesystem::exists(d / "latest.ckpt", ec) ? d : d / "checkpoints") / "latest.ckpt";
    }
    Result<proto::Checkpoint> ck = idl::ReadCheckpoint(file);
    if (!ck.ok()) return ReportError("train", ck.status());
    resume = std::make_unique<proto::Checkpoint>(std::move(ck).value());
  }
  Result<proto::RunConfig> config = BuildConfig(f, resume.get());
  if (!config.ok()) return ReportError("train", config.status());
  const RunPaths paths = PathsFor(f, *config);
  if (!resume) {
    if (Status s = CheckNewRunFolder(paths.dir, "--out"); !s.ok()) return ReportError("train", s);
  }
  // The saved config names where this run's files are, as the distributed run's does.
  config->mutable_train()->set_checkpoint_dir(paths.checkpoint_dir);
  config->mutable_train()->set_metrics_path(paths.metrics);
  Result<std::unique_ptr<run::InProcessTrainer>> trainer =
      run::InProcessTrainer::Create(*config);
  if (!trainer.ok()) return ReportError("train", trainer.status());
  run::InProcessTrainer& t = **trainer;
  // Before restoring (up to ~1 GB): a damaged validation.csv is refused in one line.
  std::optional<CheckpointValidator> validator;
  if (config->train().validation_episodes() > 0) {
    Result<CheckpointValidator> v = CheckpointValidator::Open(
        (std::filesystem::path(paths.metrics).parent_path() / "validation.csv").string(),
        paths.checkpoint_dir + "/best.ckpt", config->train().validation_episodes(),
        config->train().validation_seed());
    if (!v.ok()) return ReportError("train", v.status());
    validator.emplace(std::move(v).value());
  }
  if (resume) {
    Status s = learner::RestoreCheckpoint(*resume, learner::ViewsOf(t));
    if (s.ok()) s = t.AfterRestore();
    if (!s.ok()) return ReportError("train", InvalidArgument("--resume '" + f.resume + "': " + s.message()));
    spdlog::info("resumed {} at episode {} in {}", f.resume, t.counters().episodes, paths.dir);
    // Rows after the checkpoint were played by a run that is now rewound: dropped, so the
    // numbering continues from the checkpoint without duplicates.
    if (Status st = learner::TruncateMetricsFrom(paths.metrics, t.counters().episodes); !st.ok()) {
      return ReportError("train", st);
    }
  }
  if (Status s = EnsureWritableDir(paths.checkpoint_dir); !s.ok()) return ReportError("train", s);
  // What the run used (`cemrrl plot` groups seeds of one configuration by it) and how.
  if (Status s = WriteResolvedConfig(paths.dir, *config); !s.ok()) return ReportError("train", s);
  if (Status s = WriteRunInfo(paths.dir, "inproc", resume != nullptr); !s.ok()) {
    return ReportError("train", s);
  }
  const int64_t total = f.episodes.value_or(config->train().episodes());
  const int64_t every =
      f.checkpoint_every.value_or(config->train().checkpoint_every_episodes());
  g_trainer.store(&t);
  std::signal(SIGINT, OnTrainStopSignal);
  std::signal(SIGTERM, OnTrainStopSignal);
  RunTally tally;
  const auto t0 = std::chrono::steady_clock::now();
  const Status s = TrainLoop(t, *config, total, every, f.keep, paths, validator, &tally);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  g_trainer.store(nullptr);
  const int rc = s.ok() ? 0 : ReportError("train", s);
  if (tally.stop_reason.empty()) tally.stop_reason = s.message();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (Status st = WriteSummary(paths, *config, t, tally, rc, elapsed); !st.ok()) {
    spdlog::warn("summary not written: {}", st.message());
  }
  if (rc != 0 || t.stop_requested()) return rc;
  // As the distributed run ends: the final policy on config.eval's seeds.
  return EvaluateIntoRunFolder(*config, paths.checkpoint_dir, std::nullopt,
                               f.launch.eval_episodes.value_or(config->eval().episodes()),
                               paths.dir, "train");
}

// A seed's child `cemrrl train`: every flag given here except those --seeds sets per seed.
std::vector<std::string> ForwardedFlags(const CLI::App& sub) {
  static const std::set<std::string> kPerSeed = {"--seeds", "--parallel", "--out", "--run-id",
                                                 "--eval-episodes", "--help"};
  std::vector<std::string> args;
  for (const CLI::Option* o : sub.get_options()) {
    if (o->count() == 0 || o->get_lnames().empty()) continue;
    const std::string name = "--" + o->get_lnames().front();
    if (kPerSeed.count(name)) continue;
    if (o->get_expected_max() == 0) {  // a flag: takes no value
      for (size_t i = 0; i < o->count(); ++i) args.push_back(name);
      continue;
    }
    for (const std::string& value : o->results()) {
      args.push_back(name);
      args.push_back(value);
    }
  }
  return args;
}

bool SetsSeed(const std::vector<std::string>& sets) {
  for (const std::string& s : sets) {
    std::string key = s.substr(0, s.find('='));
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    if (key == "seed") return true;
  }
  return false;
}

std::string SelfExe() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? "/proc/self/exe" : self.string();  // a real path reads better in run.txt
}

// --seeds: checks what every seed would refuse (before any starts), then one child per
// seed, each into its own folder <base>-s<seed> with its own run id.
int RunSeedsCommand(const TrainFlags& f, const CLI::App& sub) {
  Result<std::vector<uint64_t>> seeds = ParseSeedList(f.seeds);
  if (!seeds.ok()) return ReportError("train", seeds.status());
  if (f.parallel < 1) {
    return ReportError("train", InvalidArgument("--parallel " + std::to_string(f.parallel) +
                                                ": must be >= 1 (seeds trained at once)"));
  }
  if (!f.resume.empty()) {
    return ReportError("train", InvalidArgument("--seeds cannot --resume: continue each seed's "
                                                "run with its own train --resume <run folder>"));
  }
  if (SetsSeed(f.sets)) {
    return ReportError("train", InvalidArgument("--seeds and --set seed=... conflict: --seeds "
                                                "sets each run's seed"));
  }
  if (f.config.empty()) return ReportError("train", InvalidArgument("--config is required"));
  if (!f.inproc && (!f.out.empty() || f.checkpoint_every.has_value())) {
    return ReportError("train", InvalidArgument("--out and --checkpoint-every are --inproc "
                                                "flags; the distributed seeds write "
                                                "<runs-dir>/<run id>-s<seed>/"));
  }
  if (f.launch.eval_episodes && *f.launch.eval_episodes < 0) {
    return ReportError("train", InvalidArgument("--eval-episodes " +
                                                std::to_string(*f.launch.eval_episodes) +
                                                ": must be >= 0 (0 = no evaluation)"));
  }
  Result<proto::RunConfig> config = LoadRunConfig(f.config, f.algo, f.sets);
  if (!config.ok()) return ReportError("train", config.status());
  // One run id for all seeds (one timestamp): the seeds' folders sort together.
  const std::string run_id =
      f.launch.run_id.empty() ? DefaultRunId(config->run_id()) : f.launch.run_id;
  const std::string base =
      f.inproc && !f.out.empty() ? f.out : f.launch.runs_dir + "/" + run_id;
  SeedsPlan plan;
  plan.parallel = f.parallel;
  plan.config = *config;
  plan.eval_episodes = f.launch.eval_episodes.value_or(config->eval().episodes());
  plan.table_prefix = base + "-seeds";
  const std::vector<std::string> forwarded = ForwardedFlags(sub);
  const std::string self = SelfExe();
  for (uint64_t seed : *seeds) {
    SeedRun run;
    run.seed = seed;
    run.dir = SeedRunFolder(base, seed);
    if (Status s = CheckNewRunFolder(run.dir, f.inproc ? "--out" : "--run-id"); !s.ok()) {
      return ReportError("train", s);
    }
    run.argv = {self, "train"};
    run.argv.insert(run.argv.end(), forwarded.begin(), forwarded.end());
    // The table is made once over all seeds, not once per seed.
    for (const std::string& a : {std::string("--set"), "seed=" + std::to_string(seed),
                                 std::string("--eval-episodes"), std::string("0")}) {
      run.argv.push_back(a);
    }
    if (f.inproc) {
      run.argv.insert(run.argv.end(), {"--out", run.dir});
    } else {  // the run id is the DDS partition: side by side, seeds never see each other
      run.argv.insert(run.argv.end(), {"--run-id", SeedRunFolder(run_id, seed)});
    }
    plan.runs.push_back(std::move(run));
  }
  return RunSeeds(plan);
}

std::function<int()> SetUp(CLI::App* sub) {
  auto f = std::make_shared<TrainFlags>();
  sub->add_flag("--inproc", f->inproc,
                "Algorithm 1 in one process (default: the distributed run over DDS)");
  sub->add_option("--config", f->config, "Run configuration (.pbtxt)");
  sub->add_option("--set", f->sets, kSetHelp);
  sub->add_option("--algo", f->algo, AlgoHelp());
  sub->add_option("--episodes", f->episodes, "Total episodes of the run (default: config)");
  sub->add_option("--checkpoint-every", f->checkpoint_every,
                  "Checkpoint every N episodes (default: config; 0 = only at the end)");
  sub->add_option("--keep-checkpoints", f->keep,
                  "Numbered checkpoints kept besides latest.ckpt (0 = all)")
      ->capture_default_str();
  sub->add_option("--resume", f->resume,
                  "Continue from this checkpoint (--inproc), or a distributed run's folder / "
                  "checkpoints folder (the learners resume; --episodes counts from there)");
  sub->add_option("--out", f->out,
                  "--inproc run folder (default: <runs-dir>/<run id>; with --resume, the "
                  "checkpoint's run folder); refused if it holds a run, unless resuming");
  sub->add_option("--seeds", f->seeds,
                  "Comma-separated seeds: one run per seed into <run folder>-s<seed> (with "
                  "--out DIR: DIR-s<seed>), then one table over the seeds (mean ± CI across "
                  "them; <run folder>-seeds.md)");
  sub->add_option("--parallel", f->parallel, "With --seeds: seeds trained at once")
      ->capture_default_str();
  AddLaunchFlags(sub, &f->launch, /*with_config_and_set=*/false);
  return [f, sub] {
    if (!f->seeds.empty() || sub->count("--seeds") > 0) return RunSeedsCommand(*f, *sub);
    if (sub->count("--parallel") > 0) {
      return ReportError("train", InvalidArgument("--parallel needs --seeds"));
    }
    return Run(*f);
  };
}

const CommandRegistrar kReg{"train",
                            "Train: distributed over DDS on this host (default) or in one "
                            "process (--inproc)",
                            &SetUp,
                            "cemrrl train --inproc --config deploy/configs/tuned.pbtxt --algo cemrrl-att --out runs/ah-cemrrl-s1"};

}  // namespace
}  // namespace cemrrl::deploy
