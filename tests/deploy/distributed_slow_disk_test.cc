// A slow disk (every fsync takes seconds: the LD_PRELOAD shim slow_fsync.cc) under a
// learner whose actor-critic updates are the slow part, so scored episodes queue in front
// of it while its intrinsic thread writes the merged checkpoints (three syncs each).
// Nothing may be lost. A slow disk is the likeliest reading of the CI run in which the drain
// test of distributed_loopback_test.cc lost 1 of 60 episodes; each case below lost 11–31
// of 60 (exit 3) before its fix.
#include <gtest/gtest.h>

#include <chrono>

#include "netns_harness.h"

namespace cemrrl::testing {
namespace {

using std::chrono::seconds;

// Launches the drain scenario on the slow disk; checks that nothing was lost and that
// the shim was in effect. Returns the run folder.
fs::path RunOnSlowDisk(const std::string& name, int domain_salt, int fsync_ms,
                       const std::vector<std::string>& sets) {
  const fs::path dir = FreshDir(name);
  const std::string run = UniqueRunId(name);
  std::vector<std::string> argv = {
      CEMRRL_BIN, "launch", "--config", SourcePath("deploy/configs/smoke.pbtxt"), "--actors", "2",
      "--episodes", "60", "--run-id", run, "--runs-dir", (dir / "runs").string(), "--domain",
      std::to_string(TestDomain(domain_salt)), "--eval-episodes", "0", "--max-seconds", "100",
      "--set", "distributed.max_policy_lag=1000000", "--set", "sac.ac_updates_per_episode=64",
      "--set", "sac.batch_size=256", "--set", "distributed.resend_window_episodes=0"};
  for (const std::string& s : sets) argv.insert(argv.end(), {"--set", s});
  const auto t0 = std::chrono::steady_clock::now();
  TestProcess launcher(argv, dir / "launcher.log",
                       {std::string("LD_PRELOAD=") + SLOW_FSYNC_LIB,
                        "CEMRRL_SLOW_FSYNC_MS=" + std::to_string(fsync_ms)});
  const fs::path run_dir = dir / "runs" / run;
  EXPECT_EQ(launcher.Wait(seconds(110)), 0) << RunReport(dir / "launcher.log", run_dir);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(elapsed, 3 * fsync_ms / 1000.0) << "the final checkpoint's three syncs at least";
  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  EXPECT_EQ(Int(summary, "episodes_produced"), 60);
  EXPECT_EQ(Int(summary, "episodes_ingested"), 60);
  EXPECT_EQ(Int(summary, "episodes_lost"), 0);
  EXPECT_EQ(SumStatus(summary, "learner-ac", "episodes"), 60);
  return run_dir;
}

// The actors wait at exit until the learner's reader holds what they wrote, and give up on
// a learner whose status has been silent for 5 s. The actor-critic status read the
// checkpoint marks under the lock the intrinsic thread held through its write, so every
// 6 s write silenced it.
TEST(DistributedSlowDisk, TheLearnerKeepsReportingWhileItWritesACheckpoint) {
  const fs::path run_dir = RunOnSlowDisk("slow-disk-status", 23, 2000, {});
  // Periodic checkpoints go on at the disk's pace: one that falls due while another is
  // being written is taken after it (here about every 10 episodes instead of 2).
  int numbered = 0;
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(run_dir / "checkpoints", ec)) {
    numbered += f.path().filename() != "learner-latest.ckpt" && f.path().extension() == ".ckpt";
  }
  EXPECT_GE(numbered, 3);
  if (!::testing::Test::HasFailure()) fs::remove_all(run_dir.parent_path().parent_path());
}

// With a transition queue deep enough for the whole run the actors are acknowledged and
// gone early, and everything waits in the learner. Its intrinsic thread then writes a
// 7.5 s checkpoint during the drain, with no count moving: the launcher gave up after 5 s
// and stopped it with 11 episodes still queued. A learner that is busy is waited for.
TEST(DistributedSlowDisk, TheDrainWaitsForALearnerThatIsWritingACheckpoint) {
  const fs::path run_dir =
      RunOnSlowDisk("slow-disk-drain", 24, 2500,
                    {"distributed.transition_queue_depth=8192", "train.checkpoint_every_episodes=20"});
  if (!::testing::Test::HasFailure()) fs::remove_all(run_dir.parent_path().parent_path());
}

}  // namespace
}  // namespace cemrrl::testing
