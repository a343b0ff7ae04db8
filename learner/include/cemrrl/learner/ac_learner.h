// The slow-timescale learner (docs/architecture.md §1): "turns scored trajectories into weights".
// Owns MultiRobotSac and its trajectory replay; per ingested episode (past warm-up) runs
// ac_updates_per_episode CTDE updates on batches sampled trajectory-uniform (paper) or
// transition-uniform (reference) at lr = SlowSchedule(e), e = updates so far.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/learner/batch.h"
#include "cemrrl/learner/intrinsic_learner.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/learner/sac.h"
#include "cemrrl/nn/experience.h"
#include "cemrrl/replay/transition_buffer.h"

namespace cemrrl::learner {

// What one IngestEpisode did.
struct AcReport {
  int updates = 0;                     // updates run for this episode (0 in warm-up)
  double lr = 0.0;                     // step size of the last update
  double clone_weight = 0.0;           // behaviour-cloning weight of these updates
  std::array<SacStats, kRobots> last{};  // per-robot stats of the last update
};

struct AcCounters {
  int64_t episodes = 0, transitions = 0;
  double update_seconds = 0;
};

class ActorCriticLearner {
 public:
  explicit ActorCriticLearner(const TrainOptions& options);

  // Inserts the episode (a timeout is terminal only if timeouts_terminal), then, unless
  // fewer than warmup_episodes episodes had been ingested before it (warmup_progress: a
  // learner restored without its replay re-warms), runs the updates with
  // the episode's beta (used by CEMRRL's actor loss).
  AcReport IngestEpisode(const ScoredEpisode& episode);

  // OK, or the first divergence IngestEpisode found (sticky): then no weights may be
  // published or checkpointed, and the caller stops with this error.
  const Status& health() const { return health_; }

  // The current actors as a weight message; version == updates().
  nn::PolicyWeights Weights() const;
  int64_t updates() const { return sac_.updates(); }
  const AcCounters& counters() const { return counters_; }
  AcCounters& mutable_counters() { return counters_; }  // restore

  // Networks, optimizers, temperatures, the SAC noise RNG (checkpoints).
  MultiRobotSac& sac() { return sac_; }
  // The replay-sampling RNG (checkpoints).
  Rng& rng() { return rng_; }
  const replay::TransitionBuffer& replay() const { return replay_; }
  // Checkpoints: the replay and the warm-up progress (episodes ingested since the replay was
  // last empty; updates start once it reaches warmup_episodes).
  replay::TransitionBuffer& mutable_replay() { return replay_; }
  int64_t warmup_progress() const { return ingested_since_start_; }
  void set_warmup_progress(int64_t episodes) { ingested_since_start_ = episodes; }

  // Behaviour cloning (TrainOptions::demo_episodes > 0): the teacher's demonstrations (and
  // DAgger's), recorded and pre-trained on at construction, and the RNG of the cloning mini-batches
  // (checkpoints; null without demonstrations).
  const nn::Demonstrations* demonstrations() const { return demos_.get(); }
  Rng* demo_rng() { return demos_ ? &demo_rng_ : nullptr; }
  // Successful teacher episodes among the demonstrations (the rest are DAgger's).
  int teacher_episodes() const { return teacher_episodes_; }
  // Pre-training's cloning loss (mean over robots) at its first and last step.
  double pretrain_loss_first() const { return pretrain_loss_first_; }
  double pretrain_loss_last() const { return pretrain_loss_last_; }

 private:
  void SampleBatch();
  void SampleDemoBatch();
  void Pretrain();

  TrainOptions options_;
  RecordLayout layout_;
  MultiRobotSac sac_;
  replay::TransitionBuffer replay_;
  Rng rng_;
  AcCounters counters_;
  int64_t ingested_since_start_ = 0;
  std::vector<float> records_;
  std::vector<size_t> slots_;
  std::vector<std::span<const float>> views_;
  Batch batch_;
  std::unique_ptr<nn::Demonstrations> demos_;
  int teacher_episodes_ = 0;
  Rng demo_rng_;
  DemoBatch demo_batch_;
  double pretrain_loss_first_ = 0, pretrain_loss_last_ = 0;
  Status health_;
};

}  // namespace cemrrl::learner
