#include "cemrrl/learner/intrinsic_learner.h"

#include <chrono>
#include <utility>

#include "cemrrl/base/check.h"

namespace cemrrl::learner {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

IntrinsicLearner::IntrinsicLearner(const TrainOptions& options)
    : options_(options),
      layout_(options.dims),
      rng_(DeriveSeed(options.seed, kSeedIntrinsicReplay)) {
  if (!options_.intrinsic_enabled) return;
  reward_ = std::make_unique<IntrinsicReward>(options_.intrinsic);
  replay_ = std::make_unique<replay::TransitionBuffer>(
      static_cast<size_t>(options_.intrinsic_replay_capacity), static_cast<size_t>(layout_.size));
  slots_.resize(options_.intrinsic_batch);
  views_.resize(options_.intrinsic_batch);
}

double IntrinsicLearner::beta() const { return reward_ ? reward_->beta() : 0.0; }

bool IntrinsicLearner::Ingest(const StepInfo& info, const Step& step, ScoredEpisode* out) {
  // Streaming order: one episode at a time, steps 0, 1, 2, ... (the episodic matrix C_t
  // only makes sense in order). A gap or a foreign step is dropped and counted, never fatal
  // (a transport may lose samples); a new step 0 abandons the open episode.
  if (info.t == 0) {
    if (open_) ++counters_.abandoned_episodes;
    open_ = true;
    open_info_ = info;
    open_len_ = 0;
    if (reward_) reward_->BeginEpisode();
    term_sums_ = {};
  } else if (!open_ || info.episode != open_info_.episode || info.actor != open_info_.actor ||
             info.env != open_info_.env || info.t != static_cast<int>(open_len_)) {
    ++counters_.rejected_steps;
    return false;
  }
  // Reuse the slot's vectors (no allocation once the buffers have grown).
  if (open_steps_.size() <= open_len_) open_steps_.emplace_back();
  open_steps_[open_len_] = step;
  ++open_len_;
  Step& s = open_steps_[open_len_ - 1];
  ++counters_.steps;

  if (reward_) {
    // eqs. (Novelty)-(inr) with the behaviour policy's joint log-prob.
    const auto t0 = std::chrono::steady_clock::now();
    const double joint_log_prob =
        static_cast<double>(s.log_prob[0]) + s.log_prob[1] + s.log_prob[2];
    const IntrinsicTerms terms = reward_->Score(s.joint, s.next_joint, joint_log_prob);
    s.r_int = static_cast<float>(terms.r_int);
    term_sums_.novelty += terms.novelty;
    term_sums_.bonus += terms.bonus;
    term_sums_.entropy += terms.entropy;
    counters_.score_seconds += Seconds(t0);

    // Fast timescale: updates per ingested step once warm-up is over, step size kappa_f(e)
    // with e = the number of actor-critic updates behind the step's policy.
    // A rate limit thins the rounds out within each episode; keeping the last step's round
    // keeps beta_per_episode's one step per episode.
    const bool episode_end = s.terminated || s.truncated;
    const bool due = episode_end || open_len_ % options_.intrinsic_steps_per_update == 0;
    if (due && completed_since_start_ >= options_.warmup_episodes && replay_->size() > 0) {
      const auto t1 = std::chrono::steady_clock::now();
      const double lr = options_.fast.LearningRate(info.policy_version);
      for (int u = 0; u < options_.intrinsic_updates_per_step; ++u) {
        UpdateOnce(lr, episode_end && u == 0);
      }
      counters_.update_seconds += Seconds(t1);
    }
  } else {
    s.r_int = 0.0f;
  }

  if (!(s.terminated || s.truncated)) return false;
  Finish(out);
  return true;
}

void IntrinsicLearner::UpdateOnce(double lr, bool episode_end) {
  const size_t n = slots_.size();
  replay_->SampleTransitions(n, rng_, slots_);
  for (size_t i = 0; i < n; ++i) views_[i] = replay_->record(slots_[i]);
  GatherBatch(layout_, views_, &batch_);
  counters_.last = reward_->Update(batch_, lr, episode_end);
  ++counters_.updates;
}

void IntrinsicLearner::Finish(ScoredEpisode* out) {
  open_ = false;
  const size_t len = open_len_;
  double sum = 0.0;
  for (size_t i = 0; i < len; ++i) sum += open_steps_[i].r_int;
  if (replay_) {
    // The episode joins the fast learner's own replay only once complete.
    records_.resize(len * layout_.size);
    for (size_t i = 0; i < len; ++i) {
      PackStep(layout_, open_steps_[i],
               std::span<float>(records_.data() + i * layout_.size, layout_.size));
    }
    replay_->InsertEpisode(static_cast<uint64_t>(counters_.episodes), records_);
  }
  ++counters_.episodes;
  ++completed_since_start_;
  out->first = open_info_;
  // Hand the steps over by swapping vectors, so both sides keep their capacity.
  out->steps.resize(len);
  for (size_t i = 0; i < len; ++i) std::swap(out->steps[i], open_steps_[i]);
  out->beta = beta();
  out->intrinsic_updates = counters_.updates;
  const double per_step = len > 0 ? 1.0 / static_cast<double>(len) : 0.0;
  out->mean_r_int = sum * per_step;
  out->mean_novelty = term_sums_.novelty * per_step;
  out->mean_bonus = term_sums_.bonus * per_step;
  out->mean_entropy = term_sums_.entropy * per_step;
}

}  // namespace cemrrl::learner
