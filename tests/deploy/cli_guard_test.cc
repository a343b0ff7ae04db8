// Inputs that used to be silently replaced or to crash, refused as a user meets them: a
// negative count on the command line (it used to become the config's value), inf / nan in
// a config field (trained on NaN), a replay capacity the host cannot hold (std::bad_alloc).
// Each is exit 2 with one line on stderr naming the flag or field, before anything starts.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "run_cemrrl.h"

namespace {

namespace fs = std::filesystem;
using cemrrl::testing::Cemrrl;
using cemrrl::testing::RunResult;
using cemrrl::testing::TempDir;

std::string Smoke() { return std::string(CEMRRL_SOURCE_DIR) + "/deploy/configs/smoke.pbtxt"; }

// `cemrrl <args>` in a fresh folder must exit 2 with exactly one line containing `want`,
// and leave no run folder behind.
void ExpectRefused(const std::string& name, const std::string& args, const std::string& want) {
  const fs::path dir = TempDir(name);
  const RunResult r = Cemrrl(args + " --runs-dir " + (dir / "runs").string(), dir);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(want), std::string::npos) << args << "\n" << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
  EXPECT_FALSE(fs::exists(dir / "runs")) << args;
  fs::remove_all(dir);
}

// The same for the distributed processes, which have no --runs-dir.
void ExpectProcRefused(const std::string& name, const std::string& args, const std::string& want) {
  const fs::path dir = TempDir(name);
  const RunResult r = Cemrrl(args, dir);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(want), std::string::npos) << args << "\n" << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
  fs::remove_all(dir);
}

TEST(CliGuard, LaunchRefusesNegativeCounts) {
  const std::string launch = "launch --config " + Smoke();
  ExpectRefused("neg_episodes", launch + " --episodes -5", "cemrrl launch: --episodes -5: must be >= 1");
  ExpectRefused("neg_episodes1", launch + " --episodes -1", "--episodes -1: must be >= 1");
  ExpectRefused("neg_actors", launch + " --actors -3", "--actors -3: must be >= 0");
  ExpectRefused("neg_actors1", launch + " --actors -1", "--actors -1: must be >= 0");
  ExpectRefused("neg_domain", launch + " --domain -1", "--domain -1: must be in [0, 230]");
  ExpectRefused("neg_eval", launch + " --eval-episodes -2", "--eval-episodes -2: must be >= 0");
  ExpectRefused("neg_seconds", launch + " --max-seconds -1", "--max-seconds -1: must be >= 0");
  ExpectRefused("neg_first", launch + " --first-actor-id -4", "--first-actor-id -4: must be >= 0");
  ExpectRefused("neg_restarts", launch + " --max-restarts -1", "--max-restarts -1: must be >= 0");
}

// A scenario string is made (sim::MakeScenario) before any process starts or any run folder
// is created, and launch takes the same --algo as train.
TEST(CliGuard, LaunchAndTrainCheckTheScenarioAndTheMethodFirst) {
  for (const std::string cmd : {"launch", "train"}) {
    const std::string run = cmd + " --config " + Smoke();
    ExpectRefused(cmd + "_scenario", run + " --set 'scenario=circle_crossing(hmans=3)'",
                  "unknown scenario parameter 'hmans'");
    ExpectRefused(cmd + "_scenario_param", run + " --set scenario.stop_ped=4",
                  "stop_ped=4 is not -1 or a pedestrian index");
    ExpectRefused(cmd + "_algo", run + " --algo sac", "--algo 'sac': valid: cemrrl, mr-sac");
  }
}

// `train` without --inproc shares the launcher's flags (launcher_flags.h).
TEST(CliGuard, DistributedTrainRefusesNegativeLauncherCounts) {
  const std::string train = "train --config " + Smoke();
  ExpectRefused("train_neg_actors", train + " --actors -3", "cemrrl train: --actors -3: must be >= 0");
  ExpectRefused("train_neg_eval", train + " --eval-episodes -1", "--eval-episodes -1");
}

// --episodes is a count of episodes to play in every command, so 0 is refused everywhere;
// a process without a budget says --until-stopped.
TEST(CliGuard, EveryCommandRefusesZeroOrNegativeEpisodes) {
  ExpectProcRefused("learner_neg", "learner --config " + Smoke() + " --role both --episodes -5",
                    "cemrrl learner: --episodes -5: must be >= 1 (--until-stopped runs until a "
                    "signal stops it)");
  ExpectProcRefused("learner_zero", "learner --config " + Smoke() + " --role intrinsic --episodes 0",
                    "--episodes 0: must be >= 1");
  ExpectProcRefused("actor_zero", "actor --config " + Smoke() + " --actor-id 0 --episodes 0",
                    "cemrrl actor: --episodes 0: must be >= 1");
  ExpectProcRefused("actor_both", "actor --config " + Smoke() + " --actor-id 0 --episodes 3 "
                    "--until-stopped", "--episodes and --until-stopped: give one of them");
  ExpectProcRefused("train_zero", "train --inproc --config " + Smoke() + " --episodes 0",
                    "--episodes 0: must be >= 1");
  ExpectProcRefused("launch_zero", "launch --config " + Smoke() + " --episodes 0",
                    "--episodes 0: must be >= 1");
  ExpectProcRefused("eval_zero", "eval --baseline --episodes 0", "--episodes must be >= 1");
}

// A DDS configuration file that is not there is named before anything starts. An absolute
// --dds-config used to reach the monitor's participant after the run folder was made (and,
// before that, hang on the domain registry's lock); a missing distributed.cyclone_config
// silently became the built-in loopback file.
TEST(CliGuard, AMissingDdsConfigurationFileIsRefusedBeforeAnythingStarts) {
  const std::string launch = "launch --config " + Smoke();
  ExpectRefused("dds_flag", launch + " --dds-config /nonexistent/dds.xml",
                "--dds-config '/nonexistent/dds.xml': no such file");
  ExpectRefused("dds_field", launch + " --set distributed.cyclone_config=/nonexistent/dds.xml",
                "distributed.cyclone_config '/nonexistent/dds.xml': no such file");
  ExpectProcRefused("dds_actor",
                    "actor --config " + Smoke() +
                        " --actor-id 0 --set distributed.cyclone_config=/nonexistent/dds.xml",
                    "DDS configuration file /nonexistent/dds.xml does not exist");
}

TEST(CliGuard, NonFiniteConfigValuesAreRefusedNamingTheField) {
  ExpectProcRefused("inf_base", "train --inproc --config " + Smoke() + " --set step_size.base=inf",
                    "field step_size.base: must be finite, got inf");
  ExpectProcRefused("nan_gamma", "learner --config " + Smoke() + " --role both --set sac.gamma=nan",
                    "field sac.gamma: must be finite, got nan");
  ExpectRefused("nan_tau", "launch --config " + Smoke() + " --set sac.tau=nan",
                "field sac.tau: must be finite, got nan");
}

TEST(CliGuard, AReplayBeyondMemoryIsRefusedNotBadAlloc) {
  const fs::path dir = TempDir("replay_huge");
  const RunResult r = Cemrrl("train --inproc --config " + Smoke() +
                                 " --set sac.replay_capacity=1000000000000 --out " +
                                 (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("field sac.replay_capacity: the replay memory estimate"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("MemAvailable"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("bad_alloc"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

// --actors sets this launch's share, never the range the learners accept: a multi-host run
// sets distributed.num_actors for the whole cluster, and the actors of the other hosts must
// not be refused as out of range.
TEST(CliGuard, LaunchedLearnersAcceptTheWholeClustersActorIds) {
  const fs::path dir = TempDir("cluster_ids");
  const std::string domain = std::to_string(150 + ::getpid() % 70);
  const RunResult r = Cemrrl("launch --config " + Smoke() +
                                 " --actors 1 --set distributed.num_actors=3 --episodes 2"
                                 " --eval-episodes 0 --max-seconds 30 --run-id ids --domain " +
                                 domain + " --runs-dir " + (dir / "runs").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string log = cemrrl::testing::ReadFile(dir / "runs" / "ids" / "logs" / "learner-both.log");
  EXPECT_NE(log.find("actor ids 0..2 x env ids 0..0"), std::string::npos) << log;
  fs::remove_all(dir);
}

}  // namespace
