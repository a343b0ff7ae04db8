// The slow-timescale learner (docs/architecture.md §1): "turns scored trajectories into weights".
// Owns MultiRobotSac (or, for MR-Att-RL, MultiRobotDqn) and its trajectory replay; per
// ingested episode (past warm-up) runs ac_updates_per_episode updates on batches sampled
// trajectory-uniform (paper) or transition-uniform (reference) at lr = SlowSchedule(e),
// e = updates so far.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/learner/batch.h"
#include "cemrrl/learner/dqn.h"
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
  // Per-robot stats of the last update. MR-Att-RL: critic_loss = the Huber TD loss, mean_q =
  // E[Q(o, a)] on the stored actions, alpha = epsilon of the resulting weights; the actor and
  // temperature fields stay 0.
  std::array<SacStats, kRobots> last{};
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

  // The current actors (MR-Att-RL: online Q-networks) as a weight message; version == updates().
  nn::PolicyWeights Weights() const;
  int64_t updates() const { return dqn_ ? dqn_->updates() : sac_->updates(); }
  void set_updates(int64_t n);  // restore
  const AcCounters& counters() const { return counters_; }
  AcCounters& mutable_counters() { return counters_; }  // restore

  // Distributed runs: per (actor_id, env_id) stream, the newest episode ingested, so that a
  // resent episode is refused once held; part of the learner's state, so checkpointed with
  // it (the in-process trainer leaves it empty).
  struct StreamMark {
    uint64_t actor_instance = 0;
    uint64_t episode = 0;
  };
  using StreamMarks = std::map<std::pair<uint32_t, uint32_t>, StreamMark>;
  const StreamMarks& stream_marks() const { return stream_marks_; }
  StreamMarks& mutable_stream_marks() { return stream_marks_; }

  // What the metrics' alpha_<i> columns show for an episode played with weights of
  // `played_version`: each robot's current SAC temperature, or MR-Att-RL's epsilon then.
  std::array<double, kRobots> ReportedAlpha(int64_t played_version) const;

  // Checkpoints: every network with its optimizer, whichever learner this is (SAC:
  // MultiRobotSac::VisitState; MR-Att-RL: MultiRobotDqn::VisitState), and the RNG its
  // updates draw from (SAC noise; null for MR-Att-RL, whose updates draw nothing).
  void VisitNetworks(const MultiRobotSac::StateVisitor& visit);
  Rng* update_rng() { return sac_ ? sac_->rng() : nullptr; }
  bool value_based() const { return dqn_ != nullptr; }
  // The SAC learner (CHECK: not MR-Att-RL) and the DQN learner (null unless MR-Att-RL).
  MultiRobotSac& sac();
  MultiRobotDqn* dqn() { return dqn_.get(); }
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
  // The residual anchor's pairs: this update's observations, each with the controller's
  // residual, 0.
  void AnchorAtController();
  void Pretrain();

  TrainOptions options_;
  RecordLayout layout_;
  std::unique_ptr<MultiRobotSac> sac_;  // exactly one of sac_ and dqn_
  std::unique_ptr<MultiRobotDqn> dqn_;
  replay::TransitionBuffer replay_;
  Rng rng_;
  AcCounters counters_;
  StreamMarks stream_marks_;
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
