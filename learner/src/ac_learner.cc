#include "cemrrl/learner/ac_learner.h"

#include <chrono>

#include <spdlog/spdlog.h>

#include "cemrrl/base/check.h"
#include "cemrrl/learner/demonstrations.h"

namespace cemrrl::learner {

ActorCriticLearner::ActorCriticLearner(const TrainOptions& options)
    : options_(options),
      layout_(options.dims),
      replay_(static_cast<size_t>(options.ac_replay_capacity), static_cast<size_t>(layout_.size)),
      rng_(DeriveSeed(options.seed, kSeedAcReplay)) {
  if (options_.value_based) {
    dqn_ = std::make_unique<MultiRobotDqn>(options_.dqn);
  } else {
    sac_ = std::make_unique<MultiRobotSac>(options_.sac);
  }
  slots_.resize(options_.ac_batch);
  views_.resize(options_.ac_batch);
  if (options_.demo_episodes > 0) {
    CEMRRL_CHECK_MSG(sac_, "behaviour cloning needs SAC actors");
    demo_rng_.Seed(DeriveSeed(options_.seed, kSeedDemoSample));
    Pretrain();
  }
}

namespace {
double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}
}  // namespace

void ActorCriticLearner::Pretrain() {
  const auto start = std::chrono::steady_clock::now();
  auto demos = std::make_unique<nn::Demonstrations>();
  const uint64_t env_seed = DeriveSeed(options_.seed, kSeedDemoEnv);
  const Teacher& teacher = options_.teacher;
  CollectDemonstrations(options_.world, options_.attention, teacher, options_.demo_episodes,
                        env_seed, demos.get());
  CEMRRL_CHECK_MSG(demos->size > 0, "the teacher succeeded in none of %d episodes",
                   options_.demo_episodes);
  teacher_episodes_ = demos->episodes;
  demos_ = std::move(demos);
  const double lr = options_.slow.LearningRate(0);
  std::array<std::unique_ptr<nn::Policy>, kRobots> policies;
  std::array<nn::Policy*, kRobots> student{};
  for (int round = 0; round <= options_.dagger_rounds; ++round) {
    if (round > 0) {
      // DAgger: the current clones act, the teacher labels what they reach.
      const nn::PolicyWeights w = Weights();
      for (int r = 0; r < kRobots; ++r) {
        if (!policies[r]) policies[r] = std::make_unique<nn::Policy>(options_.actor);
        const Status st = policies[r]->LoadValues(w.robots[r], w.fingerprint);
        CEMRRL_CHECK_MSG(st.ok(), "%s", st.ToString().c_str());
        student[r] = policies[r].get();
      }
      const int succeeded = CollectDemonstrations(
          options_.world, options_.attention, teacher, options_.dagger_episodes,
          DeriveSeed(env_seed, static_cast<uint64_t>(round)), demos_.get(), &student);
      // The clones act deterministically on training seeds: their success is the round's
      // progress measure, free of extra episodes.
      spdlog::info("imitation: DAgger round {}/{}: the clones succeeded in {} of {} episodes "
                   "({:.1f}%); {} pairs; L_bc {:.3f}; {:.0f} s",
                   round, options_.dagger_rounds, succeeded, options_.dagger_episodes,
                   100.0 * succeeded / options_.dagger_episodes, demos_->size,
                   pretrain_loss_last_, Seconds(start));
    }
    for (int u = 0; u < options_.clone_pretrain_updates; ++u) {
      SampleDemoBatch();
      const std::array<double, kRobots> loss = sac_->Clone(demo_batch_, lr);
      const double mean = (loss[0] + loss[1] + loss[2]) / kRobots;
      if (round == 0 && u == 0) pretrain_loss_first_ = mean;
      pretrain_loss_last_ = mean;
    }
  }
  // One line in every process that clones (in-process trainer and distributed learner alike).
  spdlog::info("imitation: the teacher succeeded in {} of {} episodes; {} DAgger rounds of {} "
               "episodes; {} pairs; {} cloning updates per round, L_bc {:.3f} -> {:.3f}",
               teacher_episodes_, options_.demo_episodes, options_.dagger_rounds,
               options_.dagger_episodes, demos_->size, options_.clone_pretrain_updates,
               pretrain_loss_first_, pretrain_loss_last_);
}

void ActorCriticLearner::SampleDemoBatch() {
  const int b = options_.clone_batch;
  const int od = demos_->obs_dim;
  for (int r = 0; r < kRobots; ++r) {
    demo_batch_.obs[r].resize(od, b);
    demo_batch_.action[r].resize(kActionDim, b);
  }
  for (int j = 0; j < b; ++j) {
    const int64_t k = static_cast<int64_t>(demo_rng_.UniformInt(static_cast<uint64_t>(demos_->size)));
    for (int r = 0; r < kRobots; ++r) {
      demo_batch_.obs[r].col(j) =
          Eigen::Map<const nn::Vector<float>>(demos_->obs[r].data() + k * od, od);
      demo_batch_.action[r].col(j) =
          Eigen::Map<const nn::Vector<float>>(demos_->action[r].data() + k * kActionDim, kActionDim);
    }
  }
}

void ActorCriticLearner::AnchorAtController() {
  for (int r = 0; r < kRobots; ++r) {
    demo_batch_.obs[r] = batch_.obs[r];
    demo_batch_.action[r].setZero(kActionDim, batch_.obs[r].cols());
  }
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
    report.lr = options_.slow.LearningRate(updates());
    SampleBatch();
    if (dqn_) {
      const std::array<DqnStats, kRobots> stats = dqn_->Update(batch_, report.lr);
      for (int i = 0; i < kRobots; ++i) {
        report.last[i] = SacStats{};
        report.last[i].critic_loss = stats[i].td_loss;
        report.last[i].mean_q = stats[i].mean_q;
        report.last[i].alpha = options_.dqn.epsilon.At(dqn_->updates());
      }
      ++report.updates;
      continue;
    }
    CloneTerm clone;
    clone.weight = demos_ ? CloneWeight(options_, counters_.episodes - 1) : 0.0;
    clone.actor_frozen = counters_.episodes - 1 < options_.critic_warmup_episodes;
    report.clone_weight = clone.weight;
    if (clone.weight > 0.0) {
      SampleDemoBatch();
      clone.demo = &demo_batch_;
    } else if (options_.residual_anchor > 0.0) {
      clone.weight = options_.residual_anchor;
      clone.q_filter = options_.residual_anchor_q_filter;
      report.clone_weight = clone.weight;
      AnchorAtController();
      clone.demo = &demo_batch_;
    }
    report.last = sac_->Update(batch_, report.lr, episode.beta, clone);
    ++report.updates;
  }
  if (health_.ok()) {
    const Status finite = dqn_ ? dqn_->CheckFinite() : sac_->CheckFinite();
    if (!finite.ok()) {
      health_ = FailedPrecondition("actor-critic learner diverged at episode " +
                                   std::to_string(counters_.episodes - 1) + ": " +
                                   finite.message());
    }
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
  w.version = updates();
  for (int r = 0; r < kRobots; ++r) {
    const nn::ParamBuffer<float>& p = dqn_ ? dqn_->agent(r).params : sac_->agent(r).actor_params;
    w.fingerprint = p.fingerprint();
    w.robots[r].assign(p.values().data(), p.values().data() + p.size());
  }
  return w;
}

void ActorCriticLearner::set_updates(int64_t n) {
  if (dqn_) {
    dqn_->set_updates(n);
  } else {
    sac_->set_updates(n);
  }
}

std::array<double, kRobots> ActorCriticLearner::ReportedAlpha(int64_t played_version) const {
  std::array<double, kRobots> out{};
  for (int i = 0; i < kRobots; ++i) {
    out[i] = dqn_ ? options_.dqn.epsilon.At(played_version) : sac_->agent(i).alpha();
  }
  return out;
}

void ActorCriticLearner::VisitNetworks(const MultiRobotSac::StateVisitor& visit) {
  if (dqn_) {
    dqn_->VisitState(visit);
  } else {
    sac_->VisitState(visit);
  }
}

MultiRobotSac& ActorCriticLearner::sac() {
  CEMRRL_CHECK_MSG(sac_, "MR-Att-RL's actor-critic learner has no SAC networks");
  return *sac_;
}

}  // namespace cemrrl::learner
