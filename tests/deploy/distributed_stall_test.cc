// A learner that stalls (SIGSTOP, as a swapped-out or debugged process does) inside and past
// its DDS lease (10 s), through the real processes of `cemrrl launch`: the launcher keeps the
// stalled learner, training goes on after each stall, and nothing is lost. The test
// recomputes the loss itself by joining the actors' rows (metrics.csv) with the learner's
// (learner_metrics.csv), and checks the summary's count and exit code against it.
//
// Past the lease, episodes that sat in transit are gone while the actor never saw the
// learner's reader go, so no re-match triggers a resend: 2-16 of ~170 episodes were lost
// here before the learner refused episodes after a gap in their stream and the actor wrote
// its unacknowledged episodes again when a live learner took none of them for 10 s.
#include <gtest/gtest.h>

#include <csignal>
#include <set>
#include <sstream>
#include <thread>

#include "netns_harness.h"

namespace cemrrl::testing {
namespace {

using std::chrono::seconds;

pid_t LearnerPid(const fs::path& run_dir) {
  std::istringstream in(ReadText(run_dir / "processes.txt"));
  std::string name;
  long pid = -1;
  int restarts = 0;
  while (in >> name >> pid >> restarts) {
    if (name == "learner-both") return static_cast<pid_t>(pid);
  }
  return -1;
}

// Distinct (actor, env, actor_episode) keys of a CSV with those columns.
std::set<std::string> Episodes(const fs::path& csv) {
  std::set<std::string> keys;
  for (const auto& r : ReadCsv(csv)) {
    keys.insert(r.at("actor") + "/" + r.at("env") + "/" + r.at("actor_episode"));
  }
  return keys;
}

TEST(DistributedStall, ALearnerStalledInsideAndPastItsLeaseLosesNothing) {
  const fs::path dir = FreshDir("stall");
  const std::string run = UniqueRunId("stall");
  const fs::path run_dir = dir / "runs" / run;
  TestProcess launcher({CEMRRL_BIN, "launch", "--config", SourcePath("deploy/configs/smoke.pbtxt"),
                        "--actors", "2", "--episodes", "3000", "--run-id", run, "--runs-dir",
                        (dir / "runs").string(), "--domain", std::to_string(TestDomain(31)),
                        "--eval-episodes", "0", "--max-seconds", "110", "--set",
                        "train.checkpoint_every_episodes=20"},
                       dir / "launcher.log");
  auto rows = [&] { return ReadCsv(run_dir / "metrics.csv").size(); };
  ASSERT_TRUE(WaitUntil([&] { return rows() >= 20; }, seconds(40))) << ReadText(dir / "launcher.log");
  const pid_t learner = LearnerPid(run_dir);
  ASSERT_GT(learner, 0);
  for (const int stall_s : {4, 13}) {  // inside the 10 s lease, then past it
    ASSERT_EQ(::kill(learner, SIGSTOP), 0);
    std::this_thread::sleep_for(seconds(stall_s));  // the fault itself: a stall this long
    ASSERT_EQ(::kill(learner, SIGCONT), 0);
    const size_t before = rows();
    // A gap is mended once the learner has taken nothing of a stream for 10 s: allow for it.
    ASSERT_TRUE(WaitUntil([&] { return rows() >= before + 30; }, seconds(60)))
        << "no progress after a " << stall_s << " s stall\n" << ReadText(dir / "launcher.log");
  }
  launcher.Signal(SIGTERM);
  const int rc = launcher.Wait(seconds(60));
  const std::string log = ReadText(dir / "launcher.log");
  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  EXPECT_EQ(LearnerPid(run_dir), learner) << "the stalled learner was kept, not replaced";
  // Independently of the summary: the episodes an actor finished (metrics.csv, the actors'
  // EpisodeStats) that the learner never ingested (learner_metrics.csv).
  const std::set<std::string> produced = Episodes(run_dir / "metrics.csv");
  const std::set<std::string> ingested = Episodes(run_dir / "learner_metrics.csv");
  ASSERT_GT(produced.size(), 40u);
  long long missing = 0;
  for (const std::string& e : produced) missing += ingested.count(e) == 0;
  EXPECT_EQ(Int(summary, "episodes_lost"), missing) << log;
  EXPECT_EQ(rc, missing > 0 ? 3 : 0) << log;
  EXPECT_EQ(Int(summary, "episodes_produced") - Int(summary, "episodes_ingested"), missing);
  EXPECT_EQ(missing, 0) << log;
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);  // kept for post-mortems
}

}  // namespace
}  // namespace cemrrl::testing
