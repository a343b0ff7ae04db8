// Shared set-up of the in-process trainer tests: a seconds-long run with tiny nets and
// batches, and helpers to build and play it.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"
#include "cemrrl/learner/inproc.h"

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

inline std::unique_ptr<InProcessTrainer> MakeTrainer(const proto::RunConfig& config) {
  Result<std::unique_ptr<InProcessTrainer>> t = InProcessTrainer::Create(config);
  EXPECT_TRUE(t.ok()) << t.status().ToString();
  return std::move(t).value();
}

inline std::vector<EpisodeReport> Play(InProcessTrainer& t, int episodes) {
  std::vector<EpisodeReport> out;
  t.Run(episodes, [&](const EpisodeReport& r) { out.push_back(r); });
  return out;
}

}  // namespace cemrrl::learner
