// `cemrrl train --seeds 1,2,3`: one training run per seed, each a child `cemrrl train`
// process with its own run folder (and so its own run id / DDS partition), one after the
// other or several side by side, then one evaluation table over the seeds: the mean ± CI
// across seeds that `cemrrl eval --runs` prints.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/proto/config.pb.h"

namespace cemrrl::run {

// "1,2,3" → {1, 2, 3}. InvalidArgument naming the entry: an empty list or entry, anything
// but a positive integer below 10⁹ (the held-out seeds start there), a seed given twice.
Result<std::vector<uint64_t>> ParseSeedList(std::string_view text);

// <base>-s<seed>: the seeds' folders sort together next to each other.
std::string SeedRunFolder(const std::string& base, uint64_t seed);

struct SeedRun {
  uint64_t seed = 0;
  std::string dir;                // its run folder; train.log there holds its output
  std::vector<std::string> argv;  // the child `cemrrl train` command line
};

struct SeedsPlan {
  std::vector<SeedRun> runs;
  int parallel = 1;           // children at once
  proto::RunConfig config;    // what every seed shares (its seed aside): the table's episodes
  int eval_episodes = 0;      // per pedestrian count; 0 = no table
  std::string table_prefix;   // <base>-seeds: the table's .md and .csv
};

// Runs the plan; returns the exit code: 0 every seed trained (and the table was made), 1 a
// seed failed (the table covers the others) or a signal stopped the runs; a last line
// names the seeds.
int RunSeeds(const SeedsPlan& plan);

}  // namespace cemrrl::run
