// Multi-process training on loopback (docs/architecture.md §2–3): the launcher starts one learner
// process (role both) and three actor processes; policy versions must rise, every actor must
// act with new versions, and every episode an actor produced must be ingested or dropped
// with a counted reason by the learner.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "netns_harness.h"

namespace cemrrl::testing {
namespace {

using std::chrono::seconds;

TEST(DistributedLoopback, ThreeActorsVersionsRiseAndEveryEpisodeIsAccountedFor) {
  const fs::path dir = FreshDir("loopback");
  const std::string run = UniqueRunId("loopback");
  // A budget the actors cannot split evenly (16 + 16 + 15), with the lag gate on (smoke's
  // distributed.max_policy_lag is the default 2).
  constexpr int kActors = 3, kEpisodes = 47;
  TestProcess launcher({CEMRRL_BIN, "launch", "--config", SourcePath("deploy/configs/smoke.pbtxt"),
                        "--actors", std::to_string(kActors), "--episodes", std::to_string(kEpisodes),
                        "--run-id", run, "--runs-dir", (dir / "runs").string(), "--domain",
                        std::to_string(TestDomain(1)), "--eval-episodes", "2", "--max-seconds", "50",
                        "--set", "eval.pretrained_policy=" +
                                     SourcePath("tests/fixtures/policies/mr-sac-crowd.policy")},
                       dir / "launcher.log");
  ASSERT_EQ(launcher.Wait(seconds(80)), 0) << RunReport(dir / "launcher.log", dir / "runs" / run);
  const fs::path run_dir = dir / "runs" / run;
  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  ASSERT_FALSE(summary.empty());

  // Actors play train.episodes split in shares (the first kEpisodes % kActors one more), so
  // the run produces exactly kEpisodes.
  EXPECT_EQ(Int(summary, "episodes"), kEpisodes);
  EXPECT_EQ(Int(summary, "restarts_total"), 0);
  EXPECT_GT(Int(summary, "newest_policy_version"), 0);
  const auto rows = ReadCsv(run_dir / "metrics.csv");
  ASSERT_EQ(rows.size(), static_cast<size_t>(kEpisodes));
  for (int a = 0; a < kActors; ++a) {
    EXPECT_EQ(Int(summary, "episodes.actor" + std::to_string(a)),
              kEpisodes / kActors + (a < kEpisodes % kActors ? 1 : 0)) << a;
    // Each actor's versions never go back and rise during the run (new weights reached it).
    std::vector<long long> versions;
    for (const auto& r : rows) {
      if (std::atoi(r.at("actor").c_str()) == a) versions.push_back(std::atoll(r.at("policy_version").c_str()));
    }
    ASSERT_FALSE(versions.empty()) << a;
    EXPECT_TRUE(std::is_sorted(versions.begin(), versions.end())) << "actor " << a;
    EXPECT_GT(versions.back(), versions.front()) << "actor " << a << " never acted with new weights";
  }

  // Accounting, from the learner's own Status counters: produced = ingested + dropped.
  const long long ingested = SumStatus(summary, "learner-intrinsic", "episodes");
  const long long dropped = SumStatus(summary, "learner-intrinsic", "dropped_episodes");
  EXPECT_EQ(ingested + dropped, kEpisodes);
  EXPECT_EQ(dropped, 0) << "a clean run drops nothing";
  EXPECT_EQ(SumStatus(summary, "learner-ac", "episodes"), ingested);
  long long steps = 0;
  for (const auto& r : rows) steps += std::atoll(r.at("steps").c_str());
  EXPECT_EQ(SumStatus(summary, "learner-intrinsic", "steps"), steps);
  EXPECT_EQ(Int(summary, "learner_rejects"), 0);
  EXPECT_EQ(Int(summary, "monitor_rejects"), 0);

  // Ended with the learner's final checkpoint and the evaluation table.
  EXPECT_TRUE(fs::exists(run_dir / "checkpoints" / "learner-latest.ckpt"));
  // Its rows: the trained policy, the scripted baseline and the shipped pretrained policy,
  // on the same test episodes, and the line that says what the columns mean.
  const std::string table = ReadText(run_dir / "eval.md");
  EXPECT_NE(table.find("| CEMRRL | 1 | 2 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| ORCA-formation | 1 | 2 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| pretrained MR-SAC | 1 | 2 |"), std::string::npos) << table;
  EXPECT_NE(ReadText(dir / "launcher.log").find("AFE: their mean formation error"),
            std::string::npos);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);  // kept for post-mortems
}

// The lag each ingested episode was learned at (metrics.csv version_lag: the learner's
// updates at ingest minus the version that played it) over a one-actor run whose learner is
// far slower than its actor (16 batch-256 updates per episode against 1 pedestrian).
long long MaxVersionLag(const std::string& name, int domain_salt, long long max_policy_lag) {
  const fs::path dir = FreshDir(name);
  const std::string run = UniqueRunId(name);
  TestProcess launcher({CEMRRL_BIN, "launch", "--config", SourcePath("deploy/configs/smoke.pbtxt"),
                        "--actors", "1", "--episodes", "30", "--run-id", run, "--runs-dir",
                        (dir / "runs").string(), "--domain", std::to_string(TestDomain(domain_salt)),
                        "--eval-episodes", "0", "--max-seconds", "60", "--set",
                        "distributed.max_policy_lag=" + std::to_string(max_policy_lag), "--set",
                        "sac.ac_updates_per_episode=16", "--set", "sac.batch_size=256"},
                       dir / "launcher.log");
  EXPECT_EQ(launcher.Wait(seconds(90)), 0) << RunReport(dir / "launcher.log", dir / "runs" / run);
  const auto rows = ReadCsv(dir / "runs" / run / "metrics.csv");
  EXPECT_EQ(rows.size(), 30u);
  long long max_lag = -1;
  for (const auto& r : rows) max_lag = std::max(max_lag, std::atoll(r.at("version_lag").c_str()));
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
  return max_lag;
}

// The staleness gates' bound, docs/architecture.md §5. With one actor and max_policy_lag L
// below one episode's U = 16 updates, at most 1 episode may be produced and not yet
// ingested when the next starts, and its weights are at most L behind the newest announced;
// so when the learner ingests it, it has learnt from at most that episode and the one whose
// weights were still on their way: lag ≤ L + 2U. Here the in-flight count is what binds
// (the slow learner announces little, so its newest weights are the actor's own); lifted,
// the actor runs ahead by up to its resend window, and the check below shows it does.
TEST(DistributedLoopback, LagGateBoundsTheVersionLagOfEveryIngestedEpisode) {
  constexpr long long kU = 16, kLag = 8;
  const long long gated = MaxVersionLag("lag-gated", 8, kLag);
  EXPECT_GE(gated, 0);
  EXPECT_LE(gated, kLag + 2 * kU);
  const long long lifted = MaxVersionLag("lag-lifted", 9, 1000000);
  EXPECT_GT(lifted, kLag + 2 * kU) << "without the gate the actor should have run ahead; "
                                      "the bound above then says nothing";
}

// The end of a run whose actor-critic updates are the slow part (64 batch-256 updates per
// episode, actors free to run ahead and not holding a resend copy): when the actors are
// done, the intrinsic learner has scored everything, but dozens of scored episodes still
// wait in the actor-critic learner's queue. The launcher lets both roles drain before it
// stops them. Watching only the intrinsic count, it lost 8 of 60 here (exit 3).
TEST(DistributedLoopback, SlowActorCriticLearnerDrainsItsBacklogBeforeItIsStopped) {
  const fs::path dir = FreshDir("drain");
  const std::string run = UniqueRunId("drain");
  TestProcess launcher({CEMRRL_BIN, "launch", "--config", SourcePath("deploy/configs/smoke.pbtxt"),
                        "--actors", "2", "--episodes", "60", "--run-id", run, "--runs-dir",
                        (dir / "runs").string(), "--domain", std::to_string(TestDomain(10)),
                        "--eval-episodes", "0", "--max-seconds", "100", "--set",
                        "distributed.max_policy_lag=1000000", "--set",
                        "sac.ac_updates_per_episode=64", "--set", "sac.batch_size=256", "--set",
                        "distributed.resend_window_episodes=0"},
                       dir / "launcher.log");
  ASSERT_EQ(launcher.Wait(seconds(110)), 0) << RunReport(dir / "launcher.log", dir / "runs" / run);
  const auto summary = ReadKeyValues(dir / "runs" / run / "summary.txt");
  EXPECT_EQ(Int(summary, "episodes_produced"), 60);
  EXPECT_EQ(Int(summary, "episodes_ingested"), 60);
  EXPECT_EQ(Int(summary, "episodes_lost"), 0);
  EXPECT_EQ(SumStatus(summary, "learner-ac", "episodes"), 60);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

// One process per learner role: each writes its own part's checkpoint on stop, and the final
// table comes from the actor-critic learner's (the intrinsic one holds no policy).
TEST(DistributedLoopback, SplitLearnersCheckpointTheirPartsAndTheirPolicyIsEvaluated) {
  const fs::path dir = FreshDir("split");
  const std::string run = UniqueRunId("split");
  TestProcess launcher({CEMRRL_BIN, "launch", "--config", SourcePath("deploy/configs/smoke.pbtxt"),
                        "--actors", "2", "--episodes", "20", "--learners", "split", "--run-id", run,
                        "--runs-dir", (dir / "runs").string(), "--domain",
                        std::to_string(TestDomain(5)), "--eval-episodes", "2", "--max-seconds", "50"},
                       dir / "launcher.log");
  ASSERT_EQ(launcher.Wait(seconds(80)), 0) << RunReport(dir / "launcher.log", dir / "runs" / run);
  const fs::path run_dir = dir / "runs" / run;
  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  EXPECT_EQ(Int(summary, "episodes"), 20);
  ASSERT_GT(Int(summary, "pids.learner-intrinsic"), 0);
  ASSERT_GT(Int(summary, "pids.learner-ac"), 0);
  EXPECT_NE(summary.at("pids.learner-intrinsic"), summary.at("pids.learner-ac"));
  EXPECT_EQ(SumStatus(summary, "learner-intrinsic", "episodes") +
                SumStatus(summary, "learner-intrinsic", "dropped_episodes"), 20);
  EXPECT_EQ(SumStatus(summary, "learner-ac", "episodes"),
            SumStatus(summary, "learner-intrinsic", "episodes"));
  EXPECT_GT(Int(summary, "weights_received"), 0);
  EXPECT_TRUE(fs::exists(run_dir / "checkpoints" / "learner-intrinsic-latest.ckpt"));
  EXPECT_TRUE(fs::exists(run_dir / "checkpoints" / "learner-ac-latest.ckpt"));
  EXPECT_FALSE(fs::exists(run_dir / "checkpoints" / "learner-latest.ckpt"));
  const std::string eval = ReadText(run_dir / "eval.md");
  EXPECT_NE(eval.find("learner-ac-latest.ckpt"), std::string::npos) << eval;
  EXPECT_NE(eval.find("| CEMRRL"), std::string::npos) << eval;
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

// A bad value is reported with its field path, exit code 2, and nothing is started.
TEST(DistributedLoopback, BadConfigurationExitsTwoBeforeStartingAnything) {
  const fs::path dir = FreshDir("badcfg");
  TestProcess launcher({CEMRRL_BIN, "launch", "--config", SourcePath("deploy/configs/smoke.pbtxt"),
                        "--set", "sac.batch_size=0", "--run-id", UniqueRunId("bad"), "--runs-dir",
                        (dir / "runs").string(), "--domain", std::to_string(TestDomain(6))},
                       dir / "launcher.log");
  EXPECT_EQ(launcher.Wait(seconds(20)), 2);
  EXPECT_NE(ReadText(dir / "launcher.log").find("batch_size"), std::string::npos)
      << ReadText(dir / "launcher.log");
  EXPECT_FALSE(fs::exists(dir / "runs"));
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

// A learner whose update goes non-finite stops the run: the learner exits 2 naming the
// divergence, the launcher exits non-zero, no weights after it reach the actors, and the
// newest learner checkpoint is the last good one (written before the divergence).
TEST(DistributedLoopback, DivergedLearnerEndsTheRunNonZeroAndKeepsTheLastGoodCheckpoint) {
  const fs::path dir = FreshDir("diverge");
  const std::string run = UniqueRunId("diverge");
  TestProcess launcher({CEMRRL_BIN, "launch", "--config", SourcePath("deploy/configs/smoke.pbtxt"),
                        "--set", "algorithm=MR_SAC", "--set", "train.warmup_episodes=2",
                        "--set", "step_size.base=1e300", "--episodes", "8", "--run-id", run,
                        "--runs-dir", (dir / "runs").string(), "--domain",
                        std::to_string(TestDomain(7)), "--max-seconds", "30"},
                       dir / "launcher.log");
  EXPECT_NE(launcher.Wait(seconds(60)), 0);
  const std::string log = ReadText(dir / "launcher.log");
  EXPECT_NE(log.find("diverged at episode 2"), std::string::npos) << log;
  const fs::path ckpt = dir / "runs" / run / "checkpoints";
  EXPECT_TRUE(fs::exists(ckpt / "learner-2.ckpt")) << log;
  for (const auto& e : fs::directory_iterator(ckpt)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "learner-2.ckpt" || name == "learner-latest.ckpt") << name;
  }
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace cemrrl::testing
