// DDS Security and the one-learner-per-run guard through the real `cemrrl` processes: a
// secured launch (--security auto) trains end to end; a bad security folder is one line
// and exit 2; the multi-host template refuses to run unsecured; a second learner or
// launcher with a live run's id is refused and the live run goes on untouched.
#include <gtest/gtest.h>

#include <algorithm>

#include "netns_harness.h"

namespace cemrrl::testing {
namespace {

using std::chrono::seconds;

const std::string& Smoke() {
  static const std::string path = SourcePath("deploy/configs/smoke.pbtxt");
  return path;
}

// Lines of text that are not empty.
size_t NonEmptyLines(const std::string& text) {
  std::istringstream in(text);
  size_t n = 0;
  for (std::string l; std::getline(in, l);) n += !l.empty();
  return n;
}

int RunToEnd(const std::vector<std::string>& argv, const fs::path& log, int timeout_s = 30) {
  TestProcess p(argv, log);
  return p.Wait(seconds(timeout_s));
}

TEST(DistributedSecurity, SecuredLaunchTrainsEndToEnd) {
  const fs::path dir = FreshDir("secrun");
  const std::string run = UniqueRunId("secrun");
  const fs::path run_dir = dir / "runs" / run;
  const int rc = RunToEnd({CEMRRL_BIN, "launch", "--config", Smoke(), "--actors", "1",
                           "--episodes", "6", "--run-id", run, "--runs-dir",
                           (dir / "runs").string(), "--domain", std::to_string(TestDomain(31)),
                           "--security", "auto", "--eval-episodes", "0", "--max-seconds", "50"},
                          dir / "launcher.log", 60);
  ASSERT_EQ(rc, 0) << ReadText(dir / "launcher.log");
  EXPECT_TRUE(fs::exists(run_dir / "security" / "identity_ca.pem"));
  const auto summary = ReadKeyValues(run_dir / "summary.txt");
  EXPECT_GE(Int(summary, "episodes"), 6) << ReadText(run_dir / "summary.txt");
  // The monitor (read-only identity) saw every episode and the learner's weights.
  EXPECT_GE(ReadCsv(run_dir / "metrics.csv").size(), 6u);
  EXPECT_GT(Int(summary, "max_version.actor0"), 0) << ReadText(run_dir / "summary.txt");
  // Every child ran secured with its own identity.
  const std::string config = ReadText(run_dir / "config.pbtxt");
  EXPECT_NE(config.find((run_dir / "security").string()), std::string::npos) << config;
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

TEST(DistributedSecurity, BadSecurityFolderIsOneLineAndExit2) {
  const fs::path dir = FreshDir("secbad");
  const std::string domain = "distributed.domain_id=" + std::to_string(TestDomain(32));
  // No such folder: the config check names the field.
  EXPECT_EQ(RunToEnd({CEMRRL_BIN, "learner", "--config", Smoke(), "--role", "both", "--set",
                      domain, "--security", (dir / "none").string()},
                     dir / "none.log"),
            2);
  EXPECT_NE(ReadText(dir / "none.log").find("distributed.security.dir"), std::string::npos)
      << ReadText(dir / "none.log");
  // A folder with the actor's certificate missing: the line names the file.
  ASSERT_EQ(RunToEnd({CEMRRL_BIN, "security", "init", "--dir", (dir / "sec").string()},
                     dir / "init.log"),
            0)
      << ReadText(dir / "init.log");
  fs::remove(dir / "sec" / "actor.pem");
  EXPECT_EQ(RunToEnd({CEMRRL_BIN, "actor", "--config", Smoke(), "--actor-id", "0", "--set",
                      domain, "--security", (dir / "sec").string()},
                     dir / "actor.log"),
            2);
  const std::string actor_log = ReadText(dir / "actor.log");
  EXPECT_NE(actor_log.find((dir / "sec" / "actor.pem").string()), std::string::npos) << actor_log;
  EXPECT_EQ(NonEmptyLines(actor_log), 1u) << actor_log;
  // The launcher checks every identity before starting anything.
  EXPECT_EQ(RunToEnd({CEMRRL_BIN, "launch", "--config", Smoke(), "--run-id", "x", "--runs-dir",
                      (dir / "runs").string(), "--domain", std::to_string(TestDomain(32)),
                      "--security", (dir / "sec").string()},
                     dir / "launch.log"),
            2);
  EXPECT_NE(ReadText(dir / "launch.log").find("actor.pem"), std::string::npos)
      << ReadText(dir / "launch.log");
  // A second init must not replace a live run's CA.
  EXPECT_EQ(RunToEnd({CEMRRL_BIN, "security", "init", "--dir", (dir / "sec").string()},
                     dir / "init2.log"),
            2);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

TEST(DistributedSecurity, MultihostTemplateRefusesToRunUnsecured) {
  const fs::path dir = FreshDir("secmh");
  EXPECT_EQ(RunToEnd({CEMRRL_BIN, "launch", "--config", Smoke(), "--run-id", "x", "--runs-dir",
                      (dir / "runs").string(), "--dds-config",
                      SourcePath("deploy/cyclonedds/multihost-template.xml")},
                     dir / "launch.log"),
            2);
  EXPECT_NE(ReadText(dir / "launch.log").find("enables DDS Security"), std::string::npos)
      << ReadText(dir / "launch.log");
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

// A hijack once possible: a second `cemrrl learner` with the run id of a live one took the
// actors over. Now it is refused before it publishes anything, and the first goes on.
TEST(DistributedSecurity, SecondLearnerWithTheSameRunIdIsRefused) {
  const fs::path dir = FreshDir("twolearners");
  const std::string run = UniqueRunId("twolearners");
  const std::vector<std::string> learner = {
      CEMRRL_BIN, "learner", "--config", Smoke(), "--role", "both", "--until-stopped",
      "--run-id", run, "--set", "distributed.domain_id=" + std::to_string(TestDomain(33)),
      "--set", "train.checkpoint_dir=" + (dir / "ckpt").string()};
  TestProcess first(learner, dir / "learner1.log");
  ASSERT_TRUE(WaitUntil([&] { return ReadText(dir / "learner1.log").find("learner: run") != std::string::npos; },
                        seconds(20))) << ReadText(dir / "learner1.log");
  TestProcess second(learner, dir / "learner2.log");
  EXPECT_EQ(second.Wait(seconds(15)), 2) << ReadText(dir / "learner2.log");
  const std::string log2 = ReadText(dir / "learner2.log");
  EXPECT_NE(log2.find("already has a live learner-"), std::string::npos) << log2;
  EXPECT_NE(log2.find(std::to_string(first.pid())), std::string::npos) << log2;
  EXPECT_EQ(log2.find("[info] learner: run"), std::string::npos) << "it must not have started: " << log2;
  // The same role split: an intrinsic-only learner clashes with the live "both" too.
  std::vector<std::string> intrinsic = learner;
  std::replace(intrinsic.begin(), intrinsic.end(), std::string("both"), std::string("intrinsic"));
  TestProcess third(intrinsic, dir / "learner3.log");
  EXPECT_EQ(third.Wait(seconds(15)), 2) << ReadText(dir / "learner3.log");
  first.Signal(SIGTERM);
  EXPECT_EQ(first.Wait(seconds(20)), 0) << ReadText(dir / "learner1.log");
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

TEST(DistributedSecurity, SecondLauncherWithTheSameRunIdIsRefused) {
  const fs::path dir = FreshDir("twolaunchers");
  const std::string run = UniqueRunId("twolaunchers");
  const fs::path run_dir = dir / "runs" / run;
  const std::vector<std::string> launch = {
      CEMRRL_BIN, "launch", "--config", Smoke(), "--actors", "1", "--episodes", "3000",
      "--run-id", run, "--runs-dir", (dir / "runs").string(), "--domain",
      std::to_string(TestDomain(34)), "--eval-episodes", "0", "--max-seconds", "40"};
  TestProcess first(launch, dir / "launcher1.log");
  ASSERT_TRUE(WaitUntil([&] { return ReadCsv(run_dir / "metrics.csv").size() >= 3; }, seconds(30)))
      << ReadText(dir / "launcher1.log");
  // Another host (here: another runs folder, so the run-folder check cannot refuse it)
  // joining the same run id on the domain.
  std::vector<std::string> elsewhere = launch;
  *std::find(elsewhere.begin(), elsewhere.end(), (dir / "runs").string()) =
      (dir / "runs-elsewhere").string();
  TestProcess second(elsewhere, dir / "launcher2.log");
  EXPECT_EQ(second.Wait(seconds(20)), 2) << ReadText(dir / "launcher2.log");
  EXPECT_NE(ReadText(dir / "launcher2.log").find("refusing to start a second launcher"),
            std::string::npos)
      << ReadText(dir / "launcher2.log");
  // The live run's metrics were not truncated and it goes on.
  const size_t before = ReadCsv(run_dir / "metrics.csv").size();
  EXPECT_GE(before, 3u);
  EXPECT_TRUE(WaitUntil([&] { return ReadCsv(run_dir / "metrics.csv").size() > before; }, seconds(20)));
  first.Signal(SIGTERM);
  EXPECT_EQ(first.Wait(seconds(45)), 0) << ReadText(dir / "launcher1.log");
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace cemrrl::testing
