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

// The episode count of the newest checkpoint the learner's first instance logged as
// written (0 if none): the lines before its successor's "resumed".
long long NewestCheckpointBeforeResume(const std::string& learner_log) {
  std::istringstream in(learner_log.substr(0, learner_log.find("] resumed ")));
  long long newest = 0;
  for (std::string line; std::getline(in, line);) {
    const size_t ck = line.find(".ckpt (");
    if (line.find("] checkpoint ") != std::string::npos && ck != std::string::npos) {
      newest = std::max(newest, std::atoll(line.c_str() + ck + 7));
    }
  }
  return newest;
}

// Rows the learner's first instance wrote to learner_metrics.csv at or past episode
// `restored`: its successor starts again from that episode, so the first instance's rows
// end where the episode column first falls. No fall means the first instance stopped
// exactly at `restored` (nothing rolled back) and the successor simply continued.
long long RowsPastCheckpointBeforeRestart(const fs::path& learner_metrics, long long restored) {
  long long past = 0, previous = -1;
  for (const auto& r : ReadCsv(learner_metrics)) {
    const long long episode = std::atoll(r.at("episode").c_str());
    if (episode <= previous) return past;
    previous = episode;
    past += episode >= restored;
  }
  return 0;
}

// All the rows the first instance wrote (the episode column never falls within one).
long long RowsBeforeRestart(const fs::path& learner_metrics) {
  long long rows = 0, previous = -1;
  for (const auto& r : ReadCsv(learner_metrics)) {
    const long long episode = std::atoll(r.at("episode").c_str());
    if (episode <= previous) break;
    previous = episode;
    ++rows;
  }
  return rows;
}

long long EpisodesOfActor(const fs::path& run_dir, int actor) {
  long long n = 0;
  for (const auto& r : ReadCsv(run_dir / "metrics.csv")) n += std::atoi(r.at("actor").c_str()) == actor;
  return n;
}

// `cemrrl launch` of smoke.pbtxt into dir/runs/<run>, bounded in episodes and time.
TestProcess LaunchSmoke(const fs::path& dir, const std::string& run, int actors, int domain_salt,
                        int max_seconds, const std::string& set) {
  return TestProcess({CEMRRL_BIN, "launch", "--config", SourcePath("deploy/configs/smoke.pbtxt"),
                      "--actors", std::to_string(actors), "--episodes", "3000", "--run-id", run,
                      "--runs-dir", (dir / "runs").string(), "--domain",
                      std::to_string(TestDomain(domain_salt)), "--eval-episodes", "0",
                      "--max-seconds", std::to_string(max_seconds), "--set", set},
                     dir / "launcher.log");
}

// Stops the first learner-both instance with `signal` and waits until the launcher has
// started its successor.
::testing::AssertionResult StopLearnerAndAwaitSuccessor(const fs::path& dir,
                                                         const fs::path& run_dir, int signal) {
  const auto [victim, restarts_before] = LiveProcess(run_dir, "learner-both");
  if (victim <= 0 || restarts_before != 0) {
    return ::testing::AssertionFailure() << "no first learner instance (pid " << victim
                                         << ", restarts " << restarts_before << ")";
  }
  if (::kill(victim, signal) != 0) return ::testing::AssertionFailure() << "kill failed";
  const bool restarted = WaitUntil([&, victim = victim] {
    const auto p = LiveProcess(run_dir, "learner-both");
    return p.first > 0 && p.first != victim && p.second == 1;
  }, seconds(15));
  if (!restarted) {
    return ::testing::AssertionFailure() << "no successor\n" << ReadText(dir / "launcher.log");
  }
  return ::testing::AssertionSuccess();
}

TEST(DistributedRestart, KilledActorIsRestartedAndItsPartialEpisodeCounted) {
  const fs::path dir = FreshDir("restart");
  const std::string run = UniqueRunId("restart");
  const fs::path run_dir = dir / "runs" / run;
  TestProcess launcher = LaunchSmoke(dir, run, 3, 2, 60, "distributed.max_policy_lag=1000000");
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
  const int rc = launcher.Wait(seconds(45));

  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  // An episode whose EpisodeStats left just before a kill may miss its last transition:
  // then it is lost, counted, and the run says so with exit 3 (never 0 after a loss).
  EXPECT_EQ(rc, Int(summary, "episodes_lost") > 0 ? 3 : 0) << ReadText(dir / "launcher.log");
  EXPECT_EQ(Int(summary, "episodes_produced") - Int(summary, "episodes_ingested"),
            Int(summary, "episodes_lost"));
  EXPECT_EQ(summary.at("stop_reason").rfind("stopped by SIGTERM", 0), 0u);
  EXPECT_EQ(Int(summary, "restarts.actor-1"), 2);
  EXPECT_EQ(Int(summary, "restarts_total"), 2);
  EXPECT_EQ(std::count(summary.at("pids.actor-1").begin(), summary.at("pids.actor-1").end(), ','), 2)
      << "three incarnations";
  // Accounting. The partial episode of a killed actor is dropped by the learner and counted
  // (it was never finished, so never produced). Finished episodes that did not arrive (one
  // whose EpisodeStats left just before the kill, or, on a loaded machine, the first of a
  // restarted actor's before the learner's side of discovery completed) are lost: counted
  // per stream, and the exit code above says so.
  const long long ingested = SumStatus(summary, "learner-intrinsic", "episodes");
  const long long dropped = SumStatus(summary, "learner-intrinsic", "dropped_episodes");
  const long long produced = Int(summary, "episodes");
  EXPECT_LE(dropped, 2) << "at most the two partial episodes";
  // A kill between an episode's last transition and its EpisodeStats leaves an episode the
  // learner has and no actor reported: at most one per kill, a learner row without a match.
  EXPECT_LE(ingested, produced + 2);
  EXPECT_LE(Int(summary, "learner_rows_unmatched"), 2);
  EXPECT_EQ(Int(summary, "episodes_ingested") + Int(summary, "learner_rows_unmatched"), ingested)
      << "the AC rows and the intrinsic count agree";
  EXPECT_EQ(Int(summary, "stream.actor1.produced") - Int(summary, "stream.actor1.ingested"),
            Int(summary, "stream.actor1.lost"));
  EXPECT_GT(Int(summary, "max_version.actor1"), 0);
  EXPECT_TRUE(fs::exists(run_dir / "checkpoints" / "learner-latest.ckpt"));
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);  // kept for post-mortems
}

// Recovery: a learner killed with SIGKILL mid-run is restarted by the launcher from its
// newest checkpoint; the actors hold while no learner reads their transitions and go on
// with the new instance; the episodes the dead one had ingested since that checkpoint are
// counted (rolled back) and resent by the actors, which kept them, so nothing is lost.
TEST(DistributedRestart, KilledLearnerIsRestartedFromItsNewestCheckpoint) {
  const fs::path dir = FreshDir("learner-restart");
  const std::string run = UniqueRunId("lrestart");
  const fs::path run_dir = dir / "runs" / run;
  constexpr int kEvery = 2;  // smoke.pbtxt's checkpoint_every_episodes
  TestProcess launcher = LaunchSmoke(dir, run, 2, 3, 90,
                                     "train.checkpoint_every_episodes=" + std::to_string(kEvery));
  const fs::path latest = run_dir / "checkpoints" / "learner-latest.ckpt";
  ASSERT_TRUE(WaitUntil([&] { return ReadCsv(run_dir / "metrics.csv").size() >= 8 && fs::exists(latest); },
                        seconds(40)))
      << ReadText(dir / "launcher.log");
  // Actors that played before the kill wrote to the dead instance (one slow to start on a
  // loaded machine may not have: its first reader is the new one, nothing to resend).
  const bool played[2] = {EpisodesOfActor(run_dir, 0) > 0, EpisodesOfActor(run_dir, 1) > 0};
  ASSERT_TRUE(StopLearnerAndAwaitSuccessor(dir, run_dir, SIGKILL));
  // Each of them resends what the dead instance had not acknowledged, once the DDS lease
  // of the dead reader ran out (its writer blocks on it until then).
  ASSERT_TRUE(WaitUntil([&] {
    for (int a = 0; a < 2; ++a) {
      const std::string log = ReadText(run_dir / "logs" / ("actor-" + std::to_string(a) + ".log"));
      if (played[a] && log.find("] resent ") == std::string::npos) return false;
    }
    return true;
  }, seconds(40))) << ReadText(dir / "launcher.log");
  // Training goes on with the new instance: more episodes reach it.
  const size_t after = ReadCsv(run_dir / "metrics.csv").size();
  ASSERT_TRUE(WaitUntil([&] { return ReadCsv(run_dir / "metrics.csv").size() >= after + 6; }, seconds(40)))
      << ReadText(dir / "launcher.log");
  launcher.Signal(SIGTERM);
  const int rc = launcher.Wait(seconds(60));
  const std::string log = ReadText(dir / "launcher.log");
  EXPECT_NE(log.find("learner-both: restarting from"), std::string::npos) << log;
  EXPECT_NE(ReadText(run_dir / "logs" / "learner-both.log").find("resumed"), std::string::npos);

  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  EXPECT_EQ(Int(summary, "restarts.learner-both"), 1);
  const long long lost = Int(summary, "episodes_lost");
  const long long rolled = Int(summary, "rolled_back.learner-both");
  // Rolled back: exactly what the dead instance ingested after the newest checkpoint it
  // finished. Not bounded by the interval: in the "both" role the actor-critic part taken
  // at a multiple of kEvery is written by the intrinsic thread, and the actor-critic thread
  // goes on meanwhile (a startup burst, or an fsync slowed by a loaded disk, lets it pass
  // several multiples).
  const size_t from = log.find(".ckpt (", log.find("learner-both: restarting from"));
  ASSERT_NE(from, std::string::npos) << log;
  const long long restored = std::atoll(log.c_str() + from + 7);
  EXPECT_GE(restored, NewestCheckpointBeforeResume(ReadText(run_dir / "logs" / "learner-both.log")))
      << "the restart resumed from the newest finished checkpoint\n" << log;
  EXPECT_EQ(rolled, RowsPastCheckpointBeforeRestart(run_dir / "learner_metrics.csv", restored)) << log;
  // The actors keep every episode until a written checkpoint holds it, so everything rolled
  // back comes again, and nothing else is lost: the dead instance's queues were resent too.
  EXPECT_EQ(Int(summary, "episodes_reingested"), rolled) << log;
  EXPECT_EQ(Int(summary, "episodes_rolled_back"), 0) << log;
  EXPECT_EQ(lost, 0) << log;
  EXPECT_EQ(Int(summary, "episodes_produced"), Int(summary, "episodes_ingested"));
  EXPECT_EQ(rc, 0) << log;
  // The restarted learner went on from the checkpoint's policy version, not from 0.
  EXPECT_GT(Int(summary, "newest_policy_version"), 0);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

// A learner killed before it wrote any checkpoint restarts from scratch, so everything it
// had ingested is rolled back. The actors kept it all (a learner acknowledges only what a
// written checkpoint holds), resend it to the new instance, and the run loses nothing.
TEST(DistributedRestart, KilledLearnerBeforeItsFirstCheckpointLosesNothing) {
  const fs::path dir = FreshDir("learner-nockpt");
  const std::string run = UniqueRunId("lnockpt");
  const fs::path run_dir = dir / "runs" / run;
  TestProcess launcher =
      LaunchSmoke(dir, run, 2, 23, 90, "train.checkpoint_every_episodes=100000");
  ASSERT_TRUE(WaitUntil([&] { return ReadCsv(run_dir / "metrics.csv").size() >= 8; }, seconds(40)))
      << ReadText(dir / "launcher.log");
  ASSERT_TRUE(StopLearnerAndAwaitSuccessor(dir, run_dir, SIGKILL));
  // The new instance has learnt from more episodes than the dead one did: the resent ones
  // and new ones (learner_metrics.csv counts each instance's rows from 0).
  const long long before = RowsBeforeRestart(run_dir / "learner_metrics.csv");
  ASSERT_TRUE(WaitUntil([&] {
    const auto rows = ReadCsv(run_dir / "learner_metrics.csv");
    return static_cast<long long>(rows.size()) >= 2 * before + 4;
  }, seconds(40))) << ReadText(dir / "launcher.log");
  launcher.Signal(SIGTERM);
  const int rc = launcher.Wait(seconds(60));
  const std::string log = ReadText(dir / "launcher.log");
  EXPECT_NE(log.find("learner-both: restarting from scratch (no checkpoint yet)"),
            std::string::npos) << log;
  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  EXPECT_GE(Int(summary, "rolled_back.learner-both"), 8) << log;
  EXPECT_EQ(Int(summary, "episodes_reingested"), Int(summary, "rolled_back.learner-both")) << log;
  EXPECT_EQ(Int(summary, "episodes_rolled_back"), 0) << log;
  EXPECT_EQ(Int(summary, "episodes_lost"), 0) << log;
  EXPECT_EQ(Int(summary, "episodes_produced"), Int(summary, "episodes_ingested"));
  EXPECT_EQ(rc, 0) << log;
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

// A learner stopped by a stray SIGTERM leaves without the DDS teardown, so its dead reader
// stays matched to the actors' writers until its lease runs out, and their resend to its
// successor blocks on it. The launcher is stopped inside that window: the actors' exit still
// delivers what the successor had not acknowledged (a resend cut short by the stop is
// written again at exit), so nothing is lost and the run exits 0.
TEST(DistributedRestart, StrayLearnerSigtermThenStopInsideTheLeaseLosesNothing) {
  const fs::path dir = FreshDir("learner-sigterm");
  const std::string run = UniqueRunId("lsigterm");
  const fs::path run_dir = dir / "runs" / run;
  TestProcess launcher = LaunchSmoke(dir, run, 2, 19, 90, "train.checkpoint_every_episodes=5");
  ASSERT_TRUE(WaitUntil([&] { return ReadCsv(run_dir / "metrics.csv").size() >= 20; }, seconds(40)))
      << ReadText(dir / "launcher.log");
  ASSERT_TRUE(StopLearnerAndAwaitSuccessor(dir, run_dir, SIGTERM));
  // Both actors took the successor's weights: its reader has matched theirs.
  ASSERT_TRUE(WaitUntil([&] {
    for (int a = 0; a < 2; ++a) {
      const std::string log = ReadText(run_dir / "logs" / ("actor-" + std::to_string(a) + ".log"));
      if (log.find("from a new learner instance") == std::string::npos) return false;
    }
    return true;
  }, seconds(30))) << ReadText(dir / "launcher.log");
  launcher.Signal(SIGTERM);
  const int rc = launcher.Wait(seconds(60));
  const std::string log = ReadText(dir / "launcher.log");
  EXPECT_NE(log.find("learner-both: restarting from"), std::string::npos) << log;
  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  EXPECT_EQ(Int(summary, "restarts.learner-both"), 1);
  EXPECT_EQ(Int(summary, "episodes_lost"), 0) << log;
  EXPECT_EQ(Int(summary, "episodes_produced"), Int(summary, "episodes_ingested")) << log;
  EXPECT_EQ(rc, Int(summary, "episodes_rolled_back") > 0 ? 3 : 0) << log;
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace cemrrl::testing
