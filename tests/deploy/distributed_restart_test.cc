// Supervision: an actor killed mid-run (SIGKILL) is restarted by the launcher with the same
// id, training continues, the learner drops and counts the partial episode, and SIGTERM to
// the launcher then stops everything cleanly (final checkpoint, exit 0).
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "netns_harness.h"

namespace cemrrl::testing {
namespace {

using std::chrono::seconds;

// pid and restart count of `name` in the launcher's processes.txt (pid -1 if absent).
std::pair<pid_t, int> LiveProcess(const fs::path& run_dir, const std::string& name) {
  std::istringstream in(ReadText(run_dir / "processes.txt"));
  std::string n;
  long pid = -1;
  int restarts = 0;
  while (in >> n >> pid >> restarts) {
    if (n == name) return {static_cast<pid_t>(pid), restarts};
  }
  return {-1, 0};
}

long long EpisodesOfActor(const fs::path& run_dir, int actor) {
  long long n = 0;
  for (const auto& r : ReadCsv(run_dir / "metrics.csv")) n += std::atoi(r.at("actor").c_str()) == actor;
  return n;
}

TEST(DistributedRestart, KilledActorIsRestartedAndItsPartialEpisodeCounted) {
  const fs::path dir = FreshDir("restart");
  const std::string run = UniqueRunId("restart");
  const fs::path run_dir = dir / "runs" / run;
  TestProcess launcher({CEMRRL_BIN, "launch", "--config", SourcePath("deploy/configs/smoke.pbtxt"),
                        "--actors", "3", "--episodes", "3000", "--run-id", run, "--runs-dir",
                        (dir / "runs").string(), "--domain", std::to_string(TestDomain(2)),
                        "--eval-episodes", "0", "--max-seconds", "60", "--set",
                        "distributed.max_policy_lag=1000000"},
                       dir / "launcher.log");
  // Two kills, each once actor 1 is producing: an actor blocked at an episode boundary has
  // no partial episode, so the lag gate is lifted (actors then wait only inside episodes, on
  // back-pressure) and two kills make "both at a boundary" vanishingly unlikely.
  for (int kill = 0; kill < 2; ++kill) {
    const long long before = EpisodesOfActor(run_dir, 1);
    ASSERT_TRUE(WaitUntil([&] { return EpisodesOfActor(run_dir, 1) >= before + 4; }, seconds(30)))
        << ReadText(dir / "launcher.log");
    const auto [victim, restarts_before] = LiveProcess(run_dir, "actor-1");
    ASSERT_GT(victim, 0);
    ASSERT_EQ(restarts_before, kill);
    ASSERT_EQ(::kill(victim, SIGKILL), 0);
    // Same id, new process.
    ASSERT_TRUE(WaitUntil([&, victim = victim] {
                  const auto p = LiveProcess(run_dir, "actor-1");
                  return p.first > 0 && p.first != victim && p.second == kill + 1;
                }, seconds(10)));
  }
  // Training continues with the restarted actor.
  const long long after = EpisodesOfActor(run_dir, 1);
  ASSERT_TRUE(WaitUntil([&] { return EpisodesOfActor(run_dir, 1) >= after + 4; }, seconds(30)))
      << ReadText(dir / "launcher.log");
  launcher.Signal(SIGTERM);
  ASSERT_EQ(launcher.Wait(seconds(45)), 0) << ReadText(dir / "launcher.log");

  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  EXPECT_EQ(summary.at("stop_reason"), "stopped by SIGTERM");
  EXPECT_EQ(Int(summary, "restarts.actor-1"), 2);
  EXPECT_EQ(Int(summary, "restarts_total"), 2);
  EXPECT_EQ(std::count(summary.at("pids.actor-1").begin(), summary.at("pids.actor-1").end(), ','), 2)
      << "three incarnations";
  // Accounting. The partial episode of a killed actor is dropped by the learner and counted.
  // An episode whose EpisodeStats left just before the kill may still miss its last
  // (batched) transition: then it is dropped and counted too. So with 2 kills:
  //   produced <= ingested + dropped <= produced + 2, and at least one drop.
  const long long ingested = SumStatus(summary, "learner-intrinsic", "episodes");
  const long long dropped = SumStatus(summary, "learner-intrinsic", "dropped_episodes");
  const long long produced = Int(summary, "episodes");
  EXPECT_GE(dropped, 1);
  EXPECT_GE(ingested + dropped, produced);
  EXPECT_LE(ingested + dropped, produced + 2);
  EXPECT_LE(ingested, produced);
  EXPECT_GT(Int(summary, "max_version.actor1"), 0);
  EXPECT_TRUE(fs::exists(run_dir / "checkpoints" / "learner-latest.ckpt"));
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);  // kept for post-mortems
}

}  // namespace
}  // namespace cemrrl::testing
