// The fast-timescale learner (docs/architecture.md §1): ingests env steps in order, scores r_int per
// step with the CEMRRL intrinsic reward, performs intrinsic_updates_per_step updates of f^,
// h, g and beta per ingested step (or per intrinsic_steps_per_update steps, a rate limit)
// on transition-uniform batches from its own replay, and
// hands every finished episode on as a scored trajectory. For MR-SAC (intrinsic disabled)
// it only passes episodes through with r_int = 0.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/learner/batch.h"
#include "cemrrl/learner/intrinsic.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/replay/transition_buffer.h"

namespace cemrrl::learner {

// A finished episode with r_int filled in, as the actor-critic learner receives it.
struct ScoredEpisode {
  StepInfo first;              // stream, episode id and policy version of step 0
  std::vector<Step> steps;
  double beta = 0.0;           // beta after the episode's last update (actor loss uses it)
  int64_t intrinsic_updates = 0;  // the intrinsic learner's version
  double mean_r_int = 0.0;
  // Per-step means of r_int's terms over the episode: N_d, b_s and c_s = -beta log pi
  // (whether or not an ablation drops them from r_int).
  double mean_novelty = 0.0, mean_bonus = 0.0, mean_entropy = 0.0;
};

// Running figures for progress lines and the benchmark.
struct IntrinsicCounters {
  int64_t steps = 0, updates = 0, episodes = 0;
  int64_t rejected_steps = 0, abandoned_episodes = 0;  // out-of-order input (dropped)
  double score_seconds = 0, update_seconds = 0;
  IntrinsicStats last;  // stats of the last update
};

class IntrinsicLearner {
 public:
  explicit IntrinsicLearner(const TrainOptions& options);

  bool enabled() const { return reward_ != nullptr; }
  // Ingests step info.t of the current episode (t == 0 starts one; steps must come in order,
  // one episode at a time: other steps are dropped and counted). Scores r_int (joint log-prob = sum of the 3 behaviour
  // log-probs), then runs the fast updates at lr = FastSchedule(info.policy_version) unless
  // fewer than warmup_episodes episodes were completed by this object. On the episode's last step
  // (terminated or truncated) inserts it into the replay, fills *out and returns true.
  bool Ingest(const StepInfo& info, const Step& step, ScoredEpisode* out);

  double beta() const;
  const IntrinsicCounters& counters() const { return counters_; }
  IntrinsicCounters& mutable_counters() { return counters_; }  // restore
  // Null for MR-SAC. Networks, optimizers and log beta for checkpoints.
  IntrinsicReward* reward() { return reward_.get(); }
  // The replay-sampling RNG (checkpoints).
  Rng& rng() { return rng_; }
  const replay::TransitionBuffer* replay() const { return replay_.get(); }
  // Checkpoints: the replay (null for MR-SAC) and the warm-up progress (episodes completed
  // since the replay was last empty; fast updates start once it reaches warmup_episodes).
  replay::TransitionBuffer* mutable_replay() { return replay_.get(); }
  int64_t warmup_progress() const { return completed_since_start_; }
  void set_warmup_progress(int64_t episodes) { completed_since_start_ = episodes; }

 private:
  void UpdateOnce(double lr, bool episode_end);
  void Finish(ScoredEpisode* out);

  TrainOptions options_;
  RecordLayout layout_;
  std::unique_ptr<IntrinsicReward> reward_;
  std::unique_ptr<replay::TransitionBuffer> replay_;
  Rng rng_;
  IntrinsicCounters counters_;
  int64_t completed_since_start_ = 0;  // warm-up counter (restored with the replay)
  StepInfo open_info_;
  bool open_ = false;
  std::vector<Step> open_steps_;  // [0, open_len_) used; longer: reusable buffers
  size_t open_len_ = 0;
  IntrinsicTerms term_sums_;  // of the open episode (novelty, bonus, entropy)
  std::vector<float> records_;
  // Batch scratch.
  std::vector<size_t> slots_;
  std::vector<std::span<const float>> views_;
  Batch batch_;
};

}  // namespace cemrrl::learner
