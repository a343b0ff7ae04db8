#include "cemrrl/learner/ac_learner.h"

#include <chrono>

#include "cemrrl/base/check.h"

namespace cemrrl::learner {

ActorCriticLearner::ActorCriticLearner(const TrainOptions& options)
    : options_(options),
      layout_(options.dims),
      sac_(options.sac),
      replay_(static_cast<size_t>(options.ac_replay_capacity), static_cast<size_t>(layout_.size)),
      rng_(StreamSeed(options.seed, kSeedAcReplay)) {
  slots_.resize(options_.ac_batch);
  views_.resize(options_.ac_batch);
}

AcReport ActorCriticLearner::IngestEpisode(const ScoredEpisode& episode) {
  CEMRRL_CHECK(!episode.steps.empty());
  // Store in D. Only `terminated` stops bootstrapping; timeouts are terminal only when
  // configured so (reference profile).
  const size_t len = episode.steps.size();
  records_.resize(len * layout_.size);
  Step terminal_copy;
  for (size_t i = 0; i < len; ++i) {
    const Step* s = &episode.steps[i];
    if (options_.timeouts_terminal && s->truncated && !s->terminated) {
      terminal_copy = *s;
      terminal_copy.terminated = true;
      s = &terminal_copy;
    }
    PackStep(layout_, *s, std::span<float>(records_.data() + i * layout_.size, layout_.size));
  }
  // Warm-up counts episodes ingested by this process (not restored): a resumed run refills
  // its replay before updating again.
  const bool past_warmup = ingested_since_start_ >= options_.warmup_episodes;
  ++ingested_since_start_;
  replay_.InsertEpisode(static_cast<uint64_t>(counters_.episodes), records_);
  ++counters_.episodes;
  counters_.transitions += static_cast<int64_t>(len);

  AcReport report;
  if (!past_warmup) return report;
  const auto t0 = std::chrono::steady_clock::now();
  for (int u = 0; u < options_.ac_updates_per_episode; ++u) {
    report.lr = options_.slow.LearningRate(sac_.updates());
    SampleBatch();
    report.last = sac_.Update(batch_, report.lr, episode.beta);
    ++report.updates;
  }
  counters_.update_seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

void ActorCriticLearner::SampleBatch() {
  const size_t n = slots_.size();
  if (options_.ac_trajectory_uniform && replay_.num_episodes() > 0) {
    replay_.SampleTrajectoryUniform(n, rng_, slots_);
  } else {
    replay_.SampleTransitions(n, rng_, slots_);
  }
  for (size_t i = 0; i < n; ++i) views_[i] = replay_.record(slots_[i]);
  GatherBatch(layout_, views_, &batch_);
}

nn::PolicyWeights ActorCriticLearner::Weights() const {
  nn::PolicyWeights w;
  w.version = sac_.updates();
  w.fingerprint = sac_.agent(0).actor_params.fingerprint();
  for (int r = 0; r < kRobots; ++r) {
    const nn::Vector<float>& v = sac_.agent(r).actor_params.values();
    w.robots[r].assign(v.data(), v.data() + v.size());
  }
  return w;
}

}  // namespace cemrrl::learner
