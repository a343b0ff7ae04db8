// Shared set-up of the in-process trainer tests: a seconds-long run with tiny nets and
// batches, and helpers to build and play it.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"
#include "cemrrl/run/inproc.h"

namespace cemrrl::learner {

struct TinyRun {
  uint64_t seed = 1;
  int humans = 1;
  std::string algorithm = "CEMRRL";
  std::string train;  // contents of the train { } block
  int sac_capacity = 2000;
  int intrinsic_capacity = 2000;
};

inline proto::RunConfig TinyConfig(const TinyRun& run, const std::string& source) {
  const std::string text =
      "seed: " + std::to_string(run.seed) + "\nscenario: \"circle_crossing(humans=" +
      std::to_string(run.humans) + ",profile=paper,time_limit=4)\"\nalgorithm: " +
      run.algorithm + "\ntrain { " + run.train + " }" +
      "\nsac { batch_size: 16 replay_capacity: " + std::to_string(run.sac_capacity) + " }" +
      "\nintrinsic { batch_size: 16 replay_capacity: " +
      std::to_string(run.intrinsic_capacity) + " }" +
      "\nnetworks { actor_hidden: [16] critic_hidden: [16] rnd_hidden: [16]"
      " rnd_out: 8 embedding_hidden: [16] embedding_dim: 8"
      " inverse_hidden: [16] attention_dim: 8 attention_heads: 2"
      " attention_ffn: 16 }";
  Result<proto::RunConfig> c = idl::ParseConfig(text, source);
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return *c;
}

inline std::unique_ptr<run::InProcessTrainer> MakeTrainer(const proto::RunConfig& config) {
  Result<std::unique_ptr<run::InProcessTrainer>> t = run::InProcessTrainer::Create(config);
  EXPECT_TRUE(t.ok()) << t.status().ToString();
  return std::move(t).value();
}

inline std::vector<EpisodeReport> Play(run::InProcessTrainer& t, int episodes) {
  std::vector<EpisodeReport> out;
  t.Run(episodes, [&](const EpisodeReport& r) { out.push_back(r); });
  return out;
}

// Every learned or played figure of an episode (timings excluded), exactly.
inline void ExpectSameEpisode(const EpisodeReport& a, const EpisodeReport& b) {
  SCOPED_TRACE("episode " + std::to_string(a.episode));
  EXPECT_EQ(a.episode, b.episode);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.outcome, b.outcome);
  EXPECT_EQ(a.afe, b.afe);
  EXPECT_EQ(a.hit_pedestrian, b.hit_pedestrian);
  EXPECT_EQ(a.hit_robot, b.hit_robot);
  for (int r = 0; r < kRobots; ++r) EXPECT_EQ(a.ext_return[r], b.ext_return[r]);
  EXPECT_EQ(a.mean_r_int, b.mean_r_int);
  EXPECT_EQ(a.policy_version, b.policy_version);
  EXPECT_EQ(a.ac_updates, b.ac_updates);
  EXPECT_EQ(a.intrinsic_updates, b.intrinsic_updates);
  EXPECT_EQ(a.ac.updates, b.ac.updates);
  EXPECT_EQ(a.ac.lr, b.ac.lr);
  for (int r = 0; r < kRobots; ++r) {
    EXPECT_EQ(a.ac.last[r].critic_loss, b.ac.last[r].critic_loss);
    EXPECT_EQ(a.ac.last[r].actor_loss, b.ac.last[r].actor_loss);
    EXPECT_EQ(a.ac.last[r].alpha_loss, b.ac.last[r].alpha_loss);
    EXPECT_EQ(a.ac.last[r].mean_q, b.ac.last[r].mean_q);
    EXPECT_EQ(a.alpha[r], b.alpha[r]);
  }
  EXPECT_EQ(a.intrinsic.rnd_loss, b.intrinsic.rnd_loss);
  EXPECT_EQ(a.intrinsic.inverse_loss, b.intrinsic.inverse_loss);
  EXPECT_EQ(a.intrinsic.beta_loss, b.intrinsic.beta_loss);
  EXPECT_EQ(a.beta, b.beta);
  EXPECT_EQ(a.fast_lr, b.fast_lr);
}

}  // namespace cemrrl::learner
