// Two runs with different run ids on the same DDS domain at the same time: the run id is the
// DDS partition, so neither learner nor launcher sees the other run's samples.
#include <gtest/gtest.h>

#include "netns_harness.h"

namespace cemrrl::testing {
namespace {

using std::chrono::seconds;

struct RunSpec {
  std::string id;
  int actors, episodes;
  std::string seed;
};

TEST(DistributedIsolation, TwoRunsOnOneDomainDoNotSeeEachOther) {
  const fs::path dir = FreshDir("isolation");
  const std::string domain = std::to_string(TestDomain(3));
  const RunSpec runs[2] = {{UniqueRunId("iso-a"), 2, 40, "7"}, {UniqueRunId("iso-b"), 1, 14, "99"}};
  std::vector<std::unique_ptr<TestProcess>> procs;
  for (const RunSpec& r : runs) {
    procs.push_back(std::make_unique<TestProcess>(
        std::vector<std::string>{CEMRRL_BIN, "launch", "--config",
                                 SourcePath("deploy/configs/smoke.pbtxt"), "--set", "seed=" + r.seed,
                                 "--actors", std::to_string(r.actors), "--episodes",
                                 std::to_string(r.episodes), "--run-id", r.id, "--runs-dir",
                                 (dir / "runs").string(), "--domain", domain, "--eval-episodes",
                                 "0", "--max-seconds", "50"},
        dir / (r.id + ".log")));
  }
  for (size_t i = 0; i < 2; ++i) {
    ASSERT_EQ(procs[i]->Wait(seconds(80)), 0) << ReadText(dir / (runs[i].id + ".log"));
  }
  for (const RunSpec& r : runs) {
    const fs::path run_dir = dir / "runs" / r.id;
    const auto summary = ReadKeyValues(run_dir / "summary.txt");
    EXPECT_EQ(Int(summary, "episodes"), r.episodes) << r.id;
    // The learner ingested exactly this run's episodes and steps, nothing of the other run.
    long long steps = 0;
    for (const auto& row : ReadCsv(run_dir / "metrics.csv")) steps += std::atoll(row.at("steps").c_str());
    EXPECT_EQ(SumStatus(summary, "learner-intrinsic", "episodes"), r.episodes) << r.id;
    EXPECT_EQ(SumStatus(summary, "learner-intrinsic", "steps"), steps) << r.id;
    EXPECT_EQ(SumStatus(summary, "learner-ac", "episodes"), r.episodes) << r.id;
    // Isolation is the partition's doing: nothing foreign even reached validation.
    EXPECT_EQ(SumStatus(summary, "learner-intrinsic", "rejects.run_id"), 0) << r.id;
    EXPECT_EQ(Int(summary, "monitor_rejects"), 0) << r.id;
    for (int a = r.actors; a < 3; ++a) EXPECT_EQ(Int(summary, "episodes.actor" + std::to_string(a)), -1);
  }
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);  // kept for post-mortems
}

}  // namespace
}  // namespace cemrrl::testing
