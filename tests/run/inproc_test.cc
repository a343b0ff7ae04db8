// run::InProcessTrainer: determinism, weight versions per episode, warm-up, and a learning smoke
// test on a tiny task (open field, short time limit, small nets).
#include "cemrrl/run/inproc.h"
#include "cemrrl/sim/env.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <map>
#include <iostream>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"
#include "tiny_trainer.h"

namespace cemrrl::learner {
namespace {

// A seconds-long CEMRRL run: 1 pedestrian, tiny nets and batches, 2 warm-up episodes.
proto::RunConfig SmallConfig(uint64_t seed, const std::string& algorithm = "CEMRRL") {
  return TinyConfig({.seed = seed, .humans = 1, .algorithm = algorithm,
                     .train = "warmup_episodes: 2"},
                    "inproc_test");
}

std::vector<EpisodeReport> RunReports(const proto::RunConfig& config, int episodes) {
  std::unique_ptr<run::InProcessTrainer> t = MakeTrainer(config);
  std::vector<EpisodeReport> reports;
  EXPECT_EQ(t->Run(episodes, [&](const EpisodeReport& r) { reports.push_back(r); }), episodes);
  return reports;
}

std::vector<double> Returns(const std::vector<EpisodeReport>& reports) {
  std::vector<double> out;
  for (const EpisodeReport& r : reports) {
    for (double v : r.ext_return) out.push_back(v);
    out.push_back(r.mean_r_int);
  }
  return out;
}

TEST(InProcessTrainer, SameSeedSameReturnsBitForBit) {
  for (const char* algorithm : {"CEMRRL", "MR_SAC", "CEMRRL_ATT", "MR_ATT_RL"}) {
    const std::vector<double> a = Returns(RunReports(SmallConfig(3, algorithm), 6));
    const std::vector<double> b = Returns(RunReports(SmallConfig(3, algorithm), 6));
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i], b[i]) << algorithm << " value " << i;  // exact, not near
    }
  }
}

TEST(InProcessTrainer, DifferentSeedDifferentReturns) {
  const std::vector<double> a = Returns(RunReports(SmallConfig(3), 4));
  const std::vector<double> b = Returns(RunReports(SmallConfig(4), 4));
  EXPECT_NE(a, b);
}

TEST(InProcessTrainer, WarmupEpisodesHaveNoUpdates) {
  proto::RunConfig config = SmallConfig(5);
  config.mutable_train()->set_warmup_episodes(3);
  config.mutable_sac()->set_ac_updates_per_episode(2);
  const std::vector<EpisodeReport> r = RunReports(config, 6);
  int64_t steps_after_warmup = 0;
  for (int e = 0; e < 6; ++e) {
    if (e < 3) {
      EXPECT_EQ(r[e].ac.updates, 0) << e;
      EXPECT_EQ(r[e].ac_updates, 0) << e;
      EXPECT_EQ(r[e].intrinsic_updates, 0) << e;
    } else {
      steps_after_warmup += r[e].steps;
      EXPECT_EQ(r[e].ac.updates, 2) << e;
      EXPECT_EQ(r[e].ac_updates, 2 * (e - 2)) << e;
      // One intrinsic update per ingested step once the warm-up episodes are complete.
      EXPECT_EQ(r[e].intrinsic_updates, steps_after_warmup) << e;
    }
  }
}

TEST(InProcessTrainer, EpisodesUseTheWeightsOfThePreviousEpisodeEnd) {
  proto::RunConfig config = SmallConfig(6);
  config.mutable_sac()->set_ac_updates_per_episode(3);
  const std::vector<EpisodeReport> r = RunReports(config, 6);
  // Version = AC updates at the end of the previous episode: swaps only at boundaries.
  EXPECT_EQ(r[0].policy_version, 0);
  for (int e = 1; e < 6; ++e) EXPECT_EQ(r[e].policy_version, r[e - 1].ac_updates) << e;
  EXPECT_GT(r[5].policy_version, 0);
}

TEST(InProcessTrainer, MrSacHasNoIntrinsicReward) {
  const std::vector<EpisodeReport> r = RunReports(SmallConfig(7, "MR_SAC"), 4);
  for (const EpisodeReport& e : r) {
    EXPECT_EQ(e.mean_r_int, 0.0);
    EXPECT_EQ(e.intrinsic_updates, 0);
  }
  EXPECT_GT(r.back().ac_updates, 0);
}

TEST(InProcessTrainer, StopRequestEndsRunAtEpisodeBoundary) {
  std::unique_ptr<run::InProcessTrainer> t = MakeTrainer(SmallConfig(8));
  int seen = 0;
  const int64_t ran = t->Run(10, [&](const EpisodeReport&) {
    if (++seen == 2) t->RequestStop();
  });
  EXPECT_EQ(ran, 2);
  EXPECT_EQ(t->counters().episodes, 2);
  EXPECT_EQ(t->Run(3), 0);  // still stopped
  t->ClearStop();
  EXPECT_EQ(t->Run(3), 3);
  EXPECT_EQ(t->counters().episodes, 5);
}

TEST(InProcessTrainer, CreateRejectsBadConfigNamingTheField) {
  proto::RunConfig config = SmallConfig(1);
  config.set_scenario("no_such_scenario()");
  Result<std::unique_ptr<run::InProcessTrainer>> t = run::InProcessTrainer::Create(config);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("scenario"), std::string::npos) << t.status().ToString();
}

// Learning smoke test: open field (no pedestrians), holonomic robots (reference world: dense
// progress shaping for the leader, formation reward for the followers), 4 s episodes, small
// nets, several AC updates per episode. The mean return over the last episodes must clearly
// exceed the first episodes'.
proto::RunConfig LearningConfig(uint64_t seed) {
  const std::string text =
      "seed: " + std::to_string(seed) +
      "\nscenario: \"open_field(profile=reference,time_limit=4)\""
      "\nprofile: REFERENCE\nalgorithm: CEMRRL"
      "\ntrain { warmup_episodes: 5 }"
      "\nsac { batch_size: 64 replay_capacity: 20000 ac_updates_per_episode: 24"
      " reward_scale: 1 initial_alpha: 0.05 critic_intrinsic_coef: 0.1 discount_rule: PER_STEP"
      " gamma: 0.95 sampling: TRANSITION_UNIFORM timeouts_terminal: false }"
      "\nintrinsic { batch_size: 32 replay_capacity: 20000 }"
      "\nstep_size { base: 1e-3 }"
      "\nnetworks { actor_hidden: [64, 64] critic_hidden: [64, 64] rnd_hidden: [32] rnd_out: 8"
      " embedding_hidden: [32] embedding_dim: 8 inverse_hidden: [32] }";
  Result<proto::RunConfig> c = idl::ParseConfig(text, "learning_smoke");
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return *c;
}

TEST(InProcessTrainer, LearnsTinyTask) {
  const char* env_seed = std::getenv("CEMRRL_SMOKE_SEED");  // local robustness checks
  const uint64_t seed = env_seed ? std::strtoull(env_seed, nullptr, 10) : 1;
  const int episodes = 240, window = 30;
  const std::vector<EpisodeReport> r = RunReports(LearningConfig(seed), episodes);
  double first = 0, last = 0;
  for (int e = 0; e < window; ++e) {
    first += r[e].ext_return_sum / window;
    last += r[episodes - window + e].ext_return_sum / window;
  }
  // The task itself, against uniformly random actions measured here on the same scenario:
  // the trained leader earns far more of its progress reward toward the goal.
  const proto::RunConfig config = LearningConfig(seed);
  Result<TrainOptions> options = MakeTrainOptions(config);
  ASSERT_TRUE(options.ok());
  sim::Env env(options->world, 777);
  Rng rng(778);
  double random_afe = 0, random_leader = 0;
  for (int e = 0; e < window; ++e) {
    if (e > 0) env.Reset();
    sim::JointAction a{};
    while (!env.done()) {
      for (double& x : a) x = rng.Uniform(-1.0, 1.0);
      env.Step(a);
    }
    random_afe += env.metrics().afe / window;
    random_leader += env.metrics().ext_return[0] / window;
  }
  double trained_afe = 0, trained_leader = 0;
  for (int e = episodes - window; e < episodes; ++e) {
    trained_afe += r[e].afe / window;
    trained_leader += r[e].ext_return[0] / window;
  }
  std::cout << "seed " << seed << ": mean return first " << window << " = " << first
            << ", last " << window << " = " << last << "; AFE random " << random_afe
            << " trained " << trained_afe << "; leader return random " << random_leader
            << " trained " << trained_leader << "\n";
  EXPECT_GT(last, first + 10.0);
  // 240 episodes teach the leader to head for its goal; formation keeping takes longer
  // (the AFE is printed, not asserted: at this budget it is no better than random).
  EXPECT_GT(trained_leader, random_leader + 4.0);
}

}  // namespace
}  // namespace cemrrl::learner

namespace cemrrl::learner {
namespace {

// Everything a checkpoint holds, captured in memory through the trainer's visitors.
struct Saved {
  std::map<std::string, std::vector<float>> values, m, v;
  std::map<std::string, int64_t> adam_steps, counters;
  std::map<std::string, Rng::Snapshot> rngs;
  std::vector<float> log_beta;
  std::unique_ptr<nn::Adam<float>> beta_adam;
  std::unique_ptr<replay::TransitionBuffer> ac_replay, intrinsic_replay;
  int64_t ac_warmup = 0, intrinsic_warmup = 0;
};

void VisitNets(run::InProcessTrainer* t,
               const std::function<void(const std::string&, nn::ParamBuffer<float>*,
                                        nn::Adam<float>*)>& visit) {
  t->ac().sac().VisitState(visit);
  if (t->intrinsic().reward()) t->intrinsic().reward()->VisitState(visit);
}

Saved Save(run::InProcessTrainer* t) {
  Saved s;
  VisitNets(t, [&](const std::string& n, nn::ParamBuffer<float>* p, nn::Adam<float>* a) {
    s.values[n].assign(p->values().data(), p->values().data() + p->size());
    if (a) {
      s.m[n].assign(a->m().data(), a->m().data() + a->m().size());
      s.v[n].assign(a->v().data(), a->v().data() + a->v().size());
      s.adam_steps[n] = a->step();
    }
  });
  const nn::Vector<float>& lb = t->intrinsic().reward()->log_beta();
  s.log_beta.assign(lb.data(), lb.data() + lb.size());
  t->VisitRngs([&](const std::string& n, Rng* r) { s.rngs[n] = r->snapshot(); });
  t->VisitCounters([&](const std::string& n, int64_t* c) { s.counters[n] = *c; });
  s.beta_adam = std::make_unique<nn::Adam<float>>(t->intrinsic().reward()->beta_adam());
  s.ac_replay = std::make_unique<replay::TransitionBuffer>(t->ac().replay());
  s.intrinsic_replay = std::make_unique<replay::TransitionBuffer>(*t->intrinsic().replay());
  s.ac_warmup = t->ac().warmup_progress();
  s.intrinsic_warmup = t->intrinsic().warmup_progress();
  return s;
}

void Restore(const Saved& s, run::InProcessTrainer* t) {
  VisitNets(t, [&](const std::string& n, nn::ParamBuffer<float>* p, nn::Adam<float>* a) {
    std::copy(s.values.at(n).begin(), s.values.at(n).end(), p->values().data());
    if (a) {
      std::copy(s.m.at(n).begin(), s.m.at(n).end(), a->m().data());
      std::copy(s.v.at(n).begin(), s.v.at(n).end(), a->v().data());
      a->set_step(s.adam_steps.at(n));
    }
  });
  std::copy(s.log_beta.begin(), s.log_beta.end(), t->intrinsic().reward()->log_beta().data());
  t->VisitRngs([&](const std::string& n, Rng* r) { r->restore(s.rngs.at(n)); });
  t->VisitCounters([&](const std::string& n, int64_t* c) { *c = s.counters.at(n); });
  t->intrinsic().reward()->beta_adam() = *s.beta_adam;
  t->ac().mutable_replay() = *s.ac_replay;
  *t->intrinsic().mutable_replay() = *s.intrinsic_replay;
  t->ac().set_warmup_progress(s.ac_warmup);
  t->intrinsic().set_warmup_progress(s.intrinsic_warmup);
  ASSERT_TRUE(t->AfterRestore().ok());
}

TEST(InProcessTrainer, RestoredStateReplaysTheNextEpisode) {
  const proto::RunConfig config = SmallConfig(9);
  std::unique_ptr<run::InProcessTrainer> a = MakeTrainer(config);
  a->Run(4);
  const Saved saved = Save(a.get());
  std::vector<EpisodeReport> next;
  a->Run(1, [&](const EpisodeReport& r) { next.push_back(r); });

  // A fresh trainer with a different seed, restored: its next episode (played with the
  // restored weights, env and noise RNGs, and its updates drawn from the restored replays)
  // is the uninterrupted run's, bit for bit.
  std::unique_ptr<run::InProcessTrainer> b = MakeTrainer(SmallConfig(99));
  b->Run(2);
  Restore(saved, b.get());
  std::vector<EpisodeReport> again;
  b->Run(1, [&](const EpisodeReport& r) { again.push_back(r); });
  ASSERT_EQ(next.size(), 1u);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].episode, next[0].episode);
  EXPECT_EQ(again[0].policy_version, next[0].policy_version);
  EXPECT_EQ(again[0].steps, next[0].steps);
  EXPECT_EQ(again[0].ext_return, next[0].ext_return);
  // After the same episode and its updates both learners hold the same actors, value for
  // value (a fingerprint would only compare the layouts).
  const nn::PolicyWeights wa = a->ac().Weights(), wb = b->ac().Weights();
  EXPECT_EQ(wb.version, wa.version);
  for (int r = 0; r < kRobots; ++r) EXPECT_EQ(wb.robots[r], wa.robots[r]) << "robot " << r;
  EXPECT_EQ(b->ac().sac().agent(1).critic_params.values(),
            a->ac().sac().agent(1).critic_params.values());
}

}  // namespace
}  // namespace cemrrl::learner
