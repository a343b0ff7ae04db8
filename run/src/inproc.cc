#include "cemrrl/run/inproc.h"

#include <chrono>

#include "cemrrl/base/check.h"
#include "cemrrl/sim/evaluation.h"

namespace cemrrl::run {

using learner::EpisodeReport;
using learner::IntrinsicCounters;
using learner::MakeTrainOptions;
using learner::TrainOptions;
using learner::kRobots;
using learner::kSeedPolicyNoise;
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

actor::ActorOptions MakeActorOptions(const TrainOptions& o) {
  actor::ActorOptions a;
  a.model = o.world;
  a.policy = o.actor;
  a.attention_view = o.attention;
  a.num_envs = 1;
  a.actor_id = 0;
  a.env_seed = o.seed;  // training seeds stay below sim::kEvalSeedBase
  a.noise_seed = DeriveSeed(o.seed, kSeedPolicyNoise);
  a.deterministic = false;
  return a;
}

Result<std::unique_ptr<InProcessTrainer>> InProcessTrainer::Create(
    const proto::RunConfig& config) {
  CEMRRL_ASSIGN_OR_RETURN(TrainOptions options, MakeTrainOptions(config));
  if (options.seed >= sim::kEvalSeedBase) {
    return InvalidArgument("config field seed: training seeds must be < 1e9 (test seeds are "
                           "disjoint), got " + std::to_string(options.seed));
  }
  return std::make_unique<InProcessTrainer>(options);
}

InProcessTrainer::InProcessTrainer(const TrainOptions& options)
    : options_(options),
      actor_(MakeActorOptions(options)),
      intrinsic_(options),
      ac_(options) {
  // Version 0: the learner's initial actors, so actor and learner start from the same nets.
  const Status st = actor_.SetWeights(ac_.Weights());
  CEMRRL_CHECK_MSG(st.ok(), "%s", st.ToString().c_str());
}

int64_t InProcessTrainer::Run(int64_t episodes, const EpisodeCallback& on_episode) {
  int64_t done = 0;
  while (done < episodes && !stop_.load() && ac_.health().ok()) {
    const EpisodeReport report = RunEpisode();
    ++done;
    if (on_episode) on_episode(report);
  }
  return done;
}

EpisodeReport InProcessTrainer::RunEpisode() {
  EpisodeReport r;
  const IntrinsicCounters before = intrinsic_.counters();
  actor::EpisodeStats stats;
  nn::StepInfo info;
  double env_seconds = 0;
  bool episode_done = false;
  // Algorithm 1, inner loop: act, step, score r_int and update the fast learner per step.
  while (!episode_done) {
    const Clock::time_point t0 = Clock::now();
    const bool ended = actor_.StepEnv(0, &step_, &info, &stats);
    env_seconds += Since(t0);
    ++counters_.env_steps;
    episode_done = intrinsic_.Ingest(info, step_, &scored_);
    CEMRRL_CHECK(episode_done == ended);
  }
  // End of episode: store the scored trajectory in D, slow updates, push the weights.
  const Clock::time_point t1 = Clock::now();
  r.ac = ac_.IngestEpisode(scored_);
  if (r.ac.updates > 0 && ac_.health().ok()) {
    const Status st = actor_.SetWeights(ac_.Weights());
    CEMRRL_CHECK_MSG(st.ok(), "%s", st.ToString().c_str());
  }
  r.ac_seconds = Since(t1);

  const IntrinsicCounters& after = intrinsic_.counters();
  r.episode = counters_.episodes++;
  r.steps = stats.metrics.steps;
  r.outcome = stats.metrics.outcome;
  r.nav_time = stats.metrics.nav_time;
  r.afe = stats.metrics.afe;
  r.hit_pedestrian = stats.metrics.hit_pedestrian;
  r.hit_robot = stats.metrics.hit_robot;
  for (int i = 0; i < kRobots; ++i) {
    r.ext_return[i] = stats.metrics.ext_return[i];
    r.ext_return_sum += r.ext_return[i];
  }
  r.alpha = ac_.ReportedAlpha(stats.policy_version);
  r.mean_r_int = scored_.mean_r_int;
  r.mean_novelty = scored_.mean_novelty;
  r.mean_bonus = scored_.mean_bonus;
  r.mean_entropy = scored_.mean_entropy;
  r.policy_version = stats.policy_version;
  r.ac_updates = ac_.updates();
  r.intrinsic_updates = after.updates;
  r.intrinsic = after.last;
  r.beta = intrinsic_.beta();
  r.fast_lr = options_.fast.LearningRate(ac_.updates());
  r.score_seconds = after.score_seconds - before.score_seconds;
  r.intrinsic_update_seconds = after.update_seconds - before.update_seconds;
  r.env_seconds = env_seconds;
  return r;
}

void InProcessTrainer::VisitRngs(const std::function<void(const std::string&, Rng*)>& visit) {
  for (int k = 0; k < actor_.num_envs(); ++k) {
    visit("env" + std::to_string(k), &actor_.env_rng(k));
    visit("policy_noise" + std::to_string(k), &actor_.noise_rng(k));
  }
  if (Rng* updates = ac_.update_rng()) visit("sac", updates);
  visit("ac_replay", &ac_.rng());
  visit("intrinsic_replay", &intrinsic_.rng());
  if (Rng* demo = ac_.demo_rng()) visit("demo", demo);
}

void InProcessTrainer::VisitCounters(
    const std::function<void(const std::string&, int64_t*)>& visit) {
  visit("episodes", &counters_.episodes);
  visit("env_steps", &counters_.env_steps);
  int64_t ac_updates = ac_.updates();
  visit("ac_updates", &ac_updates);
  ac_.set_updates(ac_updates);
  visit("ac_episodes", &ac_.mutable_counters().episodes);
  visit("ac_transitions", &ac_.mutable_counters().transitions);
  IntrinsicCounters& ic = intrinsic_.mutable_counters();
  visit("intrinsic_steps", &ic.steps);
  visit("intrinsic_updates", &ic.updates);
  visit("intrinsic_episodes", &ic.episodes);
  for (int k = 0; k < actor_.num_envs(); ++k) {
    int64_t next = static_cast<int64_t>(actor_.next_episode(k));
    visit("next_episode" + std::to_string(k), &next);
    actor_.set_next_episode(k, static_cast<uint64_t>(next));
  }
}

Status InProcessTrainer::AfterRestore() {
  actor_.RestartAll();
  return actor_.SetWeights(ac_.Weights());
}

}  // namespace cemrrl::run
