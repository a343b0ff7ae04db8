// Supervision: an actor killed mid-run (SIGKILL) is restarted by the launcher with the same
// id, training continues, the learner drops and counts the partial episode, and SIGTERM to
// the launcher then stops everything cleanly (final checkpoint, exit 0).
#include <gtest/gtest.h>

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
                        "--eval-episodes", "0", "--max-seconds", "60"},
                       dir / "launcher.log");
  ASSERT_TRUE(WaitUntil([&] { return EpisodesOfActor(run_dir, 1) >= 5; }, seconds(30)))
      << ReadText(dir / "launcher.log");
  const auto [victim, restarts_before] = LiveProcess(run_dir, "actor-1");
  ASSERT_GT(victim, 0);
  ASSERT_EQ(restarts_before, 0);
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  const long long before = EpisodesOfActor(run_dir, 1);

  // Same id, new process; then it trains on (new episodes of actor 1 arrive).
  ASSERT_TRUE(WaitUntil([&] { auto p = LiveProcess(run_dir, "actor-1");
                              return p.first > 0 && p.first != victim && p.second == 1; },
                        seconds(10)));
  ASSERT_TRUE(WaitUntil([&] { return EpisodesOfActor(run_dir, 1) >= before + 5; }, seconds(30)))
      << ReadText(dir / "launcher.log");
  launcher.Signal(SIGTERM);
  ASSERT_EQ(launcher.Wait(seconds(45)), 0) << ReadText(dir / "launcher.log");

  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  EXPECT_EQ(summary.at("stop_reason"), "stopped by SIGTERM");
  EXPECT_EQ(Int(summary, "restarts.actor-1"), 1);
  EXPECT_EQ(Int(summary, "restarts_total"), 1);
  EXPECT_NE(summary.at("pids.actor-1").find(','), std::string::npos) << "two incarnations";
  // The partial episode of the killed actor was dropped by the learner, and counted.
  const long long ingested = SumStatus(summary, "learner-intrinsic", "episodes");
  const long long dropped = SumStatus(summary, "learner-intrinsic", "dropped_episodes");
  EXPECT_GE(dropped, 1);
  // Every completed episode reached the learner (the monitor saw it, so did the learner).
  EXPECT_EQ(ingested, Int(summary, "episodes"));
  EXPECT_GT(Int(summary, "max_version.actor1"), 0);
  EXPECT_TRUE(fs::exists(run_dir / "checkpoints" / "learner-latest.ckpt"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cemrrl::testing
