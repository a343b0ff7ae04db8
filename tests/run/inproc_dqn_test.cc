// MR-Att-RL (algorithm MR_ATT_RL) in the in-process trainer (docs/behaviour.md §5.8): the
// same seed replays bit for bit, every stored action is a row of the action table, the
// report carries epsilon and the TD loss, checkpoints round-trip through a file into an
// evaluation, and on a small formation task the greedy Q-policies beat random actions.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cemrrl/actor/evaluate.h"
#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/idl/config.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/run/inproc.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/sim/scenario.h"
#include "tiny_trainer.h"

namespace cemrrl::learner {
namespace {

proto::RunConfig Small(uint64_t seed) {
  proto::RunConfig c = TinyConfig({.seed = seed, .humans = 1, .algorithm = "MR_ATT_RL",
                                   .train = "warmup_episodes: 2"},
                                  "inproc_dqn_test");
  c.mutable_sac()->set_ac_updates_per_episode(2);
  c.mutable_dqn()->set_epsilon_start(0.9);
  c.mutable_dqn()->set_epsilon_end(0.1);
  c.mutable_dqn()->set_epsilon_decay_episodes(4);  // 8 updates
  c.mutable_dqn()->set_target_update_interval(3);
  return c;
}

TEST(InprocDqn, SameSeedSameRunBitForBit) {
  std::unique_ptr<run::InProcessTrainer> a = MakeTrainer(Small(3)), b = MakeTrainer(Small(3));
  ASSERT_TRUE(a->options().value_based);
  const std::vector<EpisodeReport> ra = Play(*a, 7), rb = Play(*b, 7);
  for (size_t e = 0; e < ra.size(); ++e) ExpectSameEpisode(ra[e], rb[e]);
  EXPECT_GT(ra.back().ac_updates, 0);
  const std::vector<EpisodeReport> rc = Play(*MakeTrainer(Small(4)), 7);
  bool differs = false;
  for (size_t e = 0; e < ra.size(); ++e) differs |= ra[e].ext_return_sum != rc[e].ext_return_sum;
  EXPECT_TRUE(differs);
}

TEST(InprocDqn, ReportsEpsilonAndTdLossAndStoresOnlyTableActions) {
  std::unique_ptr<run::InProcessTrainer> t = MakeTrainer(Small(5));
  const std::vector<EpisodeReport> r = Play(*t, 9);
  const nn::EpsilonSchedule& eps = t->options().dqn.epsilon;
  EXPECT_EQ(eps.decay_updates, 8);
  for (const EpisodeReport& e : r) {
    SCOPED_TRACE("episode " + std::to_string(e.episode));
    for (int i = 0; i < kRobots; ++i) EXPECT_EQ(e.alpha[i], eps.At(e.policy_version));
    EXPECT_EQ(e.mean_r_int, 0.0);
    EXPECT_EQ(e.intrinsic_updates, 0);
    if (e.episode < 2) {
      EXPECT_EQ(e.ac.updates, 0);
      continue;
    }
    EXPECT_EQ(e.ac.updates, 2);
    for (int i = 0; i < kRobots; ++i) {
      EXPECT_GT(e.ac.last[i].critic_loss, 0.0);  // the Huber TD loss
      EXPECT_TRUE(std::isfinite(e.ac.last[i].mean_q));
      EXPECT_EQ(e.ac.last[i].actor_loss, 0.0);
      EXPECT_EQ(e.ac.last[i].alpha_loss, 0.0);
    }
  }
  EXPECT_DOUBLE_EQ(r[0].alpha[0], 0.9);
  EXPECT_DOUBLE_EQ(r.back().alpha[0], 0.1);  // version 14 > 8: decayed
  // Every action the actors played is exactly one row of the table (the learner maps it
  // back to its index by nearest row).
  const nn::DiscreteActions& table = t->options().dqn.actions;
  const RecordLayout layout(t->options().dims);
  const replay::TransitionBuffer& replay = t->ac().replay();
  ASSERT_GT(replay.size(), 0u);
  Step step;
  std::set<int> rows_played;
  for (size_t k = 0; k < replay.size(); ++k) {
    UnpackStep(layout, replay.record(k), &step);
    for (int i = 0; i < kRobots; ++i) {
      const std::span<const float> a(step.action.data() + kActionDim * i, kActionDim);
      const auto& row = table.table[table.IndexOf(a)];
      EXPECT_EQ(row[0], a[0]);
      EXPECT_EQ(row[1], a[1]);
      rows_played.insert(table.IndexOf(a));
      EXPECT_LE(step.log_prob[i], 0.0f);  // the log of a probability
    }
  }
  EXPECT_GE(rows_played.size(), 5u);  // epsilon explores the table
}

TEST(InprocDqn, CheckpointFileRoundTripEvaluatesTheGreedyPolicy) {
  const proto::RunConfig c = Small(6);
  std::unique_ptr<run::InProcessTrainer> t = MakeTrainer(c);
  Play(*t, 5);
  const proto::Checkpoint ck = CaptureCheckpoint(ViewsOf(*t), c);
  bool has_q = false, has_target = false, has_actor = false;
  for (const proto::NetworkParams& n : ck.networks()) {
    has_q |= n.name() == "robot2.q";
    has_target |= n.name() == "robot2.q_target";
    has_actor |= n.name() == "robot2.actor";
  }
  EXPECT_TRUE(has_q && has_target);
  EXPECT_FALSE(has_actor);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("inproc_dqn_" + std::to_string(::getpid()) + ".ckpt"))
                               .string();
  ASSERT_TRUE(idl::WriteCheckpointAtomic(path, ck).ok());
  Result<proto::Checkpoint> read = idl::ReadCheckpoint(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  Result<TrainOptions> o = MakeTrainOptions(read->config());
  ASSERT_TRUE(o.ok());
  Result<nn::PolicyWeights> w = PolicyWeightsFromCheckpoint(*read, o->actor);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  const nn::PolicyWeights live = t->ac().Weights();
  EXPECT_EQ(w->fingerprint, live.fingerprint);
  EXPECT_EQ(w->version, live.version);
  for (int r = 0; r < kRobots; ++r) EXPECT_EQ(w->robots[r], live.robots[r]);
  // Deterministic evaluation of the restored weights equals the live learner's, on 7
  // pedestrians too (the attention encoder takes any number of rows).
  for (int humans : {1, 7}) {
    Result<sim::WorldModel> world =
        sim::MakeScenario("circle_crossing(humans=" + std::to_string(humans) +
                          ",profile=paper,time_limit=4)");
    ASSERT_TRUE(world.ok());
    auto a = actor::EvaluatePolicy(*world, o->actor, *w, 3, 99);
    auto b = actor::EvaluatePolicy(*world, t->options().actor, live, 3, 99);
    ASSERT_TRUE(a.ok() && b.ok());
    for (int e = 0; e < 3; ++e) EXPECT_EQ((*a)[e].ext_return, (*b)[e].ext_return);
  }
  // A SAC config does not read this checkpoint's policies.
  proto::RunConfig sac = c;
  sac.set_algorithm(proto::RunConfig::MR_SAC_ATT);
  Result<TrainOptions> so = MakeTrainOptions(sac);
  ASSERT_TRUE(so.ok());
  EXPECT_FALSE(PolicyWeightsFromCheckpoint(*read, so->actor).ok());
}

// Open field, unicycles, 4 s episodes, the leader paid for progress toward its goal: the
// greedy policies after 150 episodes must earn the leader clearly more than uniformly random
// table rows on the same test episodes.
proto::RunConfig LearningConfig(uint64_t seed) {
  const std::string text =
      "seed: " + std::to_string(seed) +
      "\nscenario: \"open_field(profile=paper,time_limit=4,reward_progress_scale=2)\""
      "\nalgorithm: MR_ATT_RL"
      "\ntrain { warmup_episodes: 5 }"
      "\nsac { batch_size: 64 replay_capacity: 20000 ac_updates_per_episode: 12"
      " discount_rule: PER_STEP gamma: 0.9 sampling: TRANSITION_UNIFORM }"
      "\nstep_size { base: 1e-3 }"
      "\nnetworks { critic_hidden: [64, 64] attention_dim: 16 attention_heads: 2"
      " attention_ffn: 32 }"
      "\ndqn { epsilon_start: 1.0 epsilon_end: 0.05 epsilon_decay_episodes: 60"
      " target_update_interval: 50 }";
  Result<proto::RunConfig> c = idl::ParseConfig(text, "inproc_dqn_learning");
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return *c;
}

TEST(InprocDqn, GreedyPoliciesBeatRandomActionsOnASmallTask) {
  const char* env_seed = std::getenv("CEMRRL_SMOKE_SEED");  // local robustness checks
  const uint64_t seed = env_seed ? std::strtoull(env_seed, nullptr, 10) : 1;
  const proto::RunConfig config = LearningConfig(seed);
  std::unique_ptr<run::InProcessTrainer> t = MakeTrainer(config);
  Play(*t, 150);
  const TrainOptions& o = t->options();
  const int episodes = 40;
  const uint64_t test_seed = 1000000000;
  auto greedy = actor::EvaluatePolicy(o.world, o.actor, t->ac().Weights(), episodes, test_seed);
  ASSERT_TRUE(greedy.ok());
  Rng rng(11);
  const nn::DiscreteActions& table = o.dqn.actions;
  const std::vector<sim::EpisodeMetrics> random =
      sim::RunEpisodes(o.world, episodes, test_seed, [&](const sim::Env&) {
        sim::JointAction a{};
        for (int r = 0; r < kRobots; ++r) {
          const auto& row = table.table[rng.UniformInt(table.size())];
          a[2 * r] = row[0];
          a[2 * r + 1] = row[1];
        }
        return a;
      });
  double trained_leader = 0, random_leader = 0, trained_sum = 0, random_sum = 0;
  for (int e = 0; e < episodes; ++e) {
    trained_leader += (*greedy)[e].ext_return[0] / episodes;
    random_leader += random[e].ext_return[0] / episodes;
    for (int r = 0; r < kRobots; ++r) {
      trained_sum += (*greedy)[e].ext_return[r] / episodes;
      random_sum += random[e].ext_return[r] / episodes;
    }
  }
  std::cout << "seed " << seed << ": leader return greedy " << trained_leader << " random "
            << random_leader << "; team return greedy " << trained_sum << " random "
            << random_sum << "\n";
  EXPECT_GT(trained_leader, random_leader + 2.0);
  EXPECT_GT(trained_sum, random_sum);
}

}  // namespace
}  // namespace cemrrl::learner
