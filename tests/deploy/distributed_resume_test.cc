// Resume of the distributed run: a run stopped by SIGTERM continues with `launch --resume`
// (policy versions and the episode count go on, the budget counts from the restored
// episodes); a damaged checkpoint is refused with one line and exit 2; and a learner
// restarted WITHOUT --resume (versions from 0 again) is followed by the actors.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <regex>

#include "netns_harness.h"

namespace cemrrl::testing {
namespace {

using std::chrono::seconds;

const std::string& Smoke() {
  static const std::string path = SourcePath("deploy/configs/smoke.pbtxt");
  return path;
}

std::vector<std::string> LaunchArgs(const fs::path& dir, const std::string& run, int salt,
                                    long long episodes) {
  return {CEMRRL_BIN, "launch", "--config", Smoke(), "--actors", "1", "--episodes",
          std::to_string(episodes), "--run-id", run, "--runs-dir", (dir / "runs").string(),
          "--domain", std::to_string(TestDomain(salt)), "--eval-episodes", "0",
          "--max-seconds", "50"};
}

// The episode count of the numbered checkpoint that <prefix>-latest.ckpt links to (-1: none).
long long LatestNumber(const fs::path& ckdir, const std::string& prefix) {
  std::error_code ec;
  const fs::path latest = ckdir / (prefix + "-latest.ckpt");
  for (const auto& e : fs::directory_iterator(ckdir, ec)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (std::regex_match(name, m, std::regex(prefix + "-([0-9]+)\\.ckpt")) &&
        fs::equivalent(e.path(), latest, ec)) {
      return std::atoll(m[1].str().c_str());
    }
  }
  return -1;
}

std::vector<long long> Versions(const fs::path& metrics) {
  std::vector<long long> v;
  for (const auto& r : ReadCsv(metrics)) v.push_back(std::atoll(r.at("policy_version").c_str()));
  return v;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (!l.empty()) out.push_back(l);
  }
  return out;
}

TEST(DistributedResume, StoppedRunContinuesVersionsAndEpisodesInTheSameFolder) {
  const fs::path dir = FreshDir("resume");
  const std::string run1 = UniqueRunId("resume1");
  const fs::path dir1 = dir / "runs" / run1;
  {
    TestProcess launcher(LaunchArgs(dir, run1, 11, 3000), dir / "launcher1.log");
    ASSERT_TRUE(WaitUntil([&] {
      const std::vector<long long> v = Versions(dir1 / "metrics.csv");
      return v.size() >= 5 && v.back() > 0;
    }, seconds(30))) << ReadText(dir / "launcher1.log");
    launcher.Signal(SIGTERM);
    ASSERT_EQ(launcher.Wait(seconds(40)), 0) << ReadText(dir / "launcher1.log");
  }
  const auto summary1 = ReadKeyValues(dir1 / "summary.txt");
  const long long version1 = SumStatus(summary1, "learner-ac", "policy_version");
  const long long episodes1 = LatestNumber(dir1 / "checkpoints", "learner");
  ASSERT_GT(version1, 0);
  ASSERT_GE(episodes1, 5) << "the final checkpoint holds the ingested episodes";

  // Another --run-id than the folder's is refused: a resume continues that run.
  std::vector<std::string> other = LaunchArgs(dir, run1 + "x", 12, episodes1 + 4);
  other.insert(other.end(), {"--resume", dir1.string()});
  TestProcess refused(other, dir / "refused.log");
  EXPECT_EQ(refused.Wait(seconds(20)), 2) << ReadText(dir / "refused.log");

  // The total budget is the restored episodes + 4: this launch plays exactly 4 more, into
  // the same folder, numbering its episodes on from the checkpoint's.
  std::vector<std::string> args = LaunchArgs(dir, run1, 12, episodes1 + 4);
  args.insert(args.end(), {"--resume", dir1.string()});
  TestProcess launcher(args, dir / "launcher2.log");
  ASSERT_EQ(launcher.Wait(seconds(45)), 0) << ReadText(dir / "launcher2.log");
  EXPECT_FALSE(fs::exists(dir / "runs" / (run1 + "x")));
  const auto summary2 = ReadKeyValues(dir1 / "summary.txt");
  EXPECT_EQ(summary2.at("stop_reason"), "reached 4 episodes");
  EXPECT_EQ(Int(summary2, "episodes"), 4);
  // Versions continue: the actors play the restored weights first, then newer ones.
  EXPECT_GE(Int(summary2, "first_policy_version"), version1);
  EXPECT_GT(Int(summary2, "newest_policy_version"), version1) << "training proceeds";
  const auto rows = ReadCsv(dir1 / "metrics.csv");
  ASSERT_EQ(rows.size(), static_cast<size_t>(episodes1 + 4));
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(std::atoll(rows[i].at("episode").c_str()), static_cast<long long>(i)) << "row " << i;
  }
  for (size_t i = static_cast<size_t>(episodes1); i < rows.size(); ++i) {
    EXPECT_GE(std::atoll(rows[i].at("policy_version").c_str()), version1) << "row " << i;
  }
  // The episode counter continues: the final checkpoint counts the restored ones too.
  EXPECT_EQ(LatestNumber(dir1 / "checkpoints", "learner"), episodes1 + 4)
      << ReadText(dir1 / "logs" / "learner-both.log");
  EXPECT_NE(ReadText(dir1 / "logs" / "learner-both.log").find("resumed " + (dir1 / "checkpoints").string()),
            std::string::npos);
  EXPECT_EQ(ReadKeyValues(dir1 / "run.txt").count("resume1.start_time"), 1u);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

// Split learners: each role checkpoints and resumes its own part; a part is refused by
// the other role with one line.
TEST(DistributedResume, SplitLearnersResumeTheirOwnParts) {
  const fs::path dir = FreshDir("resume_split");
  const std::string run1 = UniqueRunId("split1");
  const fs::path dir1 = dir / "runs" / run1, dir2 = dir1;  // a resume continues the folder
  std::vector<std::string> args = LaunchArgs(dir, run1, 16, 4);
  args.insert(args.end(), {"--learners", "split"});
  {
    TestProcess launcher(args, dir / "launcher1.log");
    ASSERT_EQ(launcher.Wait(seconds(45)), 0) << ReadText(dir / "launcher1.log");
  }
  const fs::path ck1 = dir1 / "checkpoints";
  ASSERT_EQ(LatestNumber(ck1, "learner-ac"), 4);
  ASSERT_EQ(LatestNumber(ck1, "learner-intrinsic"), 4);
  const long long version1 = SumStatus(ReadKeyValues(dir1 / "summary.txt"), "learner-ac", "policy_version");
  ASSERT_GT(version1, 0);

  auto refused = [&](const std::string& role, const fs::path& resume, const std::string& why) {
    TestProcess p({CEMRRL_BIN, "learner", "--config", Smoke(), "--until-stopped", "--set",
                   "distributed.domain_id=" + std::to_string(TestDomain(17)), "--role", role,
                   "--resume", resume.string()},
                  dir / "refused.log");
    EXPECT_EQ(p.Wait(seconds(20)), 2) << role;
    const std::vector<std::string> lines = Lines(ReadText(dir / "refused.log"));
    ASSERT_EQ(lines.size(), 1u) << ReadText(dir / "refused.log");
    EXPECT_NE(lines[0].find(why), std::string::npos) << lines[0];
  };
  refused("actor-critic", ck1 / "learner-intrinsic-latest.ckpt", "lacks the part of --role actor-critic");
  refused("both", ck1, "no checkpoint with the intrinsic and actor-critic parts");

  args = LaunchArgs(dir, run1, 18, 8);
  args.insert(args.end(), {"--learners", "split", "--resume", dir1.string()});
  TestProcess launcher(args, dir / "launcher2.log");
  ASSERT_EQ(launcher.Wait(seconds(45)), 0) << ReadText(dir / "launcher2.log");
  const auto summary2 = ReadKeyValues(dir2 / "summary.txt");
  EXPECT_EQ(Int(summary2, "episodes"), 4);
  EXPECT_GE(Int(summary2, "first_policy_version"), version1);
  EXPECT_GT(Int(summary2, "newest_policy_version"), version1);
  EXPECT_EQ(LatestNumber(dir2 / "checkpoints", "learner-ac"), 8);
  EXPECT_EQ(LatestNumber(dir2 / "checkpoints", "learner-intrinsic"), 8);
  EXPECT_NE(ReadText(dir2 / "logs" / "learner-intrinsic.log").find("learner-intrinsic-latest.ckpt (role intrinsic)"),
            std::string::npos);
  EXPECT_NE(ReadText(dir2 / "logs" / "learner-ac.log").find("learner-ac-latest.ckpt (role actor_critic)"),
            std::string::npos);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

TEST(DistributedResume, DamagedCheckpointIsRefusedWithOneLine) {
  const fs::path dir = FreshDir("resume_bad");
  // A real checkpoint (the in-process smoke run writes the same format), then cut in half.
  ASSERT_EQ(Shell(std::string(CEMRRL_BIN) + " train --inproc --config " + Smoke() +
                  " --episodes 1 --out " + (dir / "inproc").string()), 0);
  const std::string full = ReadText(dir / "inproc" / "checkpoints" / "latest.ckpt");
  ASSERT_GT(full.size(), 1000u);
  fs::create_directories(dir / "cut");
  const fs::path cut = dir / "cut" / "learner-latest.ckpt";
  std::ofstream(cut, std::ios::binary) << full.substr(0, full.size() / 2);
  auto learner = [&](const std::string& role, const fs::path& resume) {
    return std::vector<std::string>{CEMRRL_BIN, "learner", "--config", Smoke(), "--until-stopped",
                                    "--set", "distributed.domain_id=" + std::to_string(TestDomain(13)),
                                    "--role", role, "--resume", resume.string()};
  };
  for (const char* role : {"both", "intrinsic", "actor-critic"}) {
    for (const fs::path& arg : {cut, cut.parent_path()}) {  // the file, or its folder
      TestProcess p(learner(role, arg), dir / "learner.log");
      EXPECT_EQ(p.Wait(seconds(20)), 2) << role;
      const std::vector<std::string> lines = Lines(ReadText(dir / "learner.log"));
      ASSERT_EQ(lines.size(), 1u) << ReadText(dir / "learner.log");
      EXPECT_NE(lines[0].find(cut.string()), std::string::npos) << lines[0];
    }
  }
  // The launcher checks before anything starts.
  std::vector<std::string> args = LaunchArgs(dir, UniqueRunId("resume_bad"), 14, 10);
  args.insert(args.end(), {"--resume", cut.parent_path().string()});
  TestProcess launcher(args, dir / "launcher.log");
  EXPECT_EQ(launcher.Wait(seconds(20)), 2);
  EXPECT_NE(ReadText(dir / "launcher.log").find(cut.string()), std::string::npos)
      << ReadText(dir / "launcher.log");
  // An in-process checkpoint holds both parts: the distributed learners accept it.
  TestProcess ok(learner("actor-critic", dir / "inproc" / "checkpoints"), dir / "ok.log");
  EXPECT_TRUE(WaitUntil([&] { return ReadText(dir / "ok.log").find("learner: run") != std::string::npos; },
                        seconds(20))) << ReadText(dir / "ok.log");
  EXPECT_NE(ReadText(dir / "ok.log").find("resumed"), std::string::npos) << ReadText(dir / "ok.log");
  ok.Signal(SIGTERM);
  EXPECT_EQ(ok.Wait(seconds(20)), 0) << ReadText(dir / "ok.log");
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

// Actors must not ignore a learner that restarted from scratch (versions below theirs).
TEST(DistributedResume, LearnerRestartedWithoutResumeIsFollowed) {
  const fs::path dir = FreshDir("relearn");
  const std::string run = UniqueRunId("relearn");
  const std::string domain = std::to_string(TestDomain(15));
  const fs::path xml = SourcePath("deploy/cyclonedds/loopback.xml");
  const std::vector<std::string> env = {"CYCLONEDDS_URI=file://" + xml.string(),
                                        "CEMRRL_DDS_CONFIG=" + xml.string()};
  const std::vector<std::string> learner = {
      CEMRRL_BIN, "learner", "--config", Smoke(), "--role", "both", "--until-stopped",
      "--run-id", run, "--set", "distributed.domain_id=" + domain, "--set",
      "distributed.cyclone_config=" + xml.string(), "--set",
      "train.checkpoint_dir=" + (dir / "ckpt").string()};
  auto first = std::make_unique<TestProcess>(learner, dir / "learner1.log", env);
  ASSERT_TRUE(WaitUntil([&] { return ReadText(dir / "learner1.log").find("learner: run") != std::string::npos; },
                        seconds(20)));
  const fs::path run_dir = dir / "runs" / run;
  TestProcess launcher({CEMRRL_BIN, "launch", "--config", Smoke(), "--learners", "none",
                        "--actors", "1", "--episodes", "3000", "--run-id", run, "--runs-dir",
                        (dir / "runs").string(), "--domain", domain, "--dds-config",
                        xml.string(), "--eval-episodes", "0", "--max-seconds", "80"},
                       dir / "launcher.log", env);
  ASSERT_TRUE(WaitUntil([&] {
    const std::vector<long long> v = Versions(run_dir / "metrics.csv");
    return !v.empty() && v.back() >= 3;
  }, seconds(30))) << ReadText(dir / "launcher.log");
  first.reset();  // SIGKILL: no checkpoint, nothing to resume from
  const size_t at_kill = Versions(run_dir / "metrics.csv").size();
  TestProcess second(learner, dir / "learner2.log", env);
  // The new learner counts from 0; the actor takes its weights, resends what the dead one
  // had not acknowledged (so the new one's versions soon pass the old), and goes on. The
  // new learner's first update can come seconds after its first weights on a loaded
  // machine, so the run waits for an episode played with a trained version rather than
  // looking at whichever episode happens to be last.
  ASSERT_TRUE(WaitUntil([&] {
    const std::string actor_log = ReadText(run_dir / "logs" / "actor-0.log");
    const std::vector<long long> v = Versions(run_dir / "metrics.csv");
    return actor_log.find("from a new learner instance") != std::string::npos &&
           actor_log.find("] resent ") != std::string::npos && v.size() >= at_kill + 5 &&
           v.back() > 0;
  }, seconds(40))) << ReadText(dir / "launcher.log") << ReadText(run_dir / "logs" / "actor-0.log")
                   << ReadText(dir / "learner2.log");
  EXPECT_NE(ReadText(dir / "learner2.log").find("learner: run"), std::string::npos);
  launcher.Signal(SIGTERM);
  EXPECT_EQ(launcher.Wait(seconds(30)), 0) << ReadText(dir / "launcher.log");
  second.Signal(SIGTERM);
  EXPECT_EQ(second.Wait(seconds(20)), 0) << ReadText(dir / "learner2.log");
  EXPECT_TRUE(fs::exists(dir / "ckpt" / "learner-latest.ckpt"));
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace cemrrl::testing
