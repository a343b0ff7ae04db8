// `cemrrl config`, `cemrrl scenarios`, `cemrrl --version` and the spelling of --algo, run as
// a user would.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "run_cemrrl.h"

namespace {

namespace fs = std::filesystem;
using cemrrl::testing::Cemrrl;
using cemrrl::testing::ReadFile;
using cemrrl::testing::RunResult;
using cemrrl::testing::TempDir;

const std::string kSmoke = std::string(CEMRRL_SOURCE_DIR) + "/deploy/configs/smoke.pbtxt";

bool Has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }

class ConfigCli : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = TempDir("config"); }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  RunResult Run(const std::string& args) { return Cemrrl(args, dir_); }
  // Exit 2 with one line on stderr containing `want`.
  void ExpectRefused(const std::string& args, const std::string& want) {
    const RunResult r = Run(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_TRUE(Has(r.err, want)) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
  }
  fs::path dir_;
};

TEST_F(ConfigCli, ResolvedPrintsEveryFieldAndTheScenarioAndLoadsAgain) {
  const RunResult r = Run("config --resolved --config " + kSmoke);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Fields smoke.pbtxt leaves at their defaults, and the resolved scenario parameters.
  for (const char* want : {"tau: 0.005", "followers_bootstrap_at_goal: false", "(--algo cemrrl)",
                           "novelty_loss: L2_NORM", "#   humans=1\n", "#   time_limit=21\n",
                           "#   reward_success=100\n", "#   k_nearest=5\n"}) {
    EXPECT_TRUE(Has(r.out, want)) << want << "\n" << r.out;
  }
  // The output is a config: fed back, it resolves to itself.
  const fs::path again = dir_ / "resolved.pbtxt";
  std::ofstream(again) << r.out;
  const RunResult r2 = Run("config --resolved --config " + again.string());
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  EXPECT_EQ(r2.out, r.out);
  // Without --resolved: only what is set.
  const RunResult plain = Run("config --config " + kSmoke);
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_FALSE(Has(plain.out, "tau:"));
}

TEST_F(ConfigCli, ThePretrainedPolicyIsFoundFromAnyWorkingFolder) {
  // Run from a temporary folder: the config names the policy as a repository path.
  const std::string config = std::string(CEMRRL_SOURCE_DIR) + "/deploy/configs/default.pbtxt";
  const std::string elsewhere = "cd " + dir_.string() + " && " + CEMRRL_BIN;
  const RunResult r = cemrrl::testing::Run(elsewhere, "config --resolved --config " + config, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string want = "pretrained_policy: \"" +
                           (fs::path(CEMRRL_SOURCE_DIR) /
                            "deploy/policies/cemrrl-att-along-heading.policy")
                               .lexically_normal()
                               .string() +
                           "\"";
  EXPECT_TRUE(Has(r.out, want)) << want << "\n" << r.out;
  // A path found nowhere stays as written (the run's table then says why it has no rows).
  const RunResult missing =
      cemrrl::testing::Run(elsewhere, "config --resolved --config " + config +
                                  " --set eval.pretrained_policy=nowhere/x.policy", dir_);
  ASSERT_EQ(missing.exit_code, 0) << missing.err;
  EXPECT_TRUE(Has(missing.out, "pretrained_policy: \"nowhere/x.policy\"")) << missing.out;
}

TEST_F(ConfigCli, AlgoAndSetAreAppliedAsTrainAppliesThem) {
  RunResult r = Run("config --config " + kSmoke + " --algo mr-sac");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "algorithm: MR_SAC\n")) << r.out;
  EXPECT_TRUE(Has(r.out, "(--algo mr-sac)")) << r.out;
  // The config's enum names are the same methods.
  r = Run("config --config " + kSmoke + " --algo CEMRRL_ATT");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "(--algo cemrrl-att)")) << r.out;
  r = Run("config --config " + kSmoke + " --algo nf_eb");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "ablation: NF_EB")) << r.out;
  // Reward terms through --set, next to the scenario's own parameters.
  r = Run("config --resolved --config " + kSmoke +
          " --set scenario.reward_success=25 --set scenario.humans=3 --set sac.tau=0.01");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "scenario: \"circle_crossing(humans=3,profile=paper,reward_success=25)\""))
      << r.out;
  EXPECT_TRUE(Has(r.out, "#   reward_success=25\n")) << r.out;
  EXPECT_TRUE(Has(r.out, "#   humans=3\n")) << r.out;
  EXPECT_TRUE(Has(r.out, "tau: 0.01\n")) << r.out;
}

TEST_F(ConfigCli, BadValuesListWhatIsValid) {
  ExpectRefused("config --config " + kSmoke + " --algo sac-9000",
                "--algo 'sac-9000': valid: cemrrl, mr-sac, cemrrl-att, mr-sac-att, mr-att-rl, eb-pe, "
                "nf-pe, nf-eb");
  ExpectRefused("config --config " + kSmoke + " --set algorithm=SAC",
                "valid: CEMRRL, MR_SAC, CEMRRL_ATT, MR_SAC_ATT, MR_ATT_RL");
  const fs::path bad = dir_ / "bad.pbtxt";
  std::ofstream(bad) << "seed: 2\nprofile: PAPR\n";
  ExpectRefused("config --config " + bad.string(), "valid: PAPER, REFERENCE");
  ExpectRefused("config --config " + kSmoke + " --set scenario.hmans=3",
                "unknown scenario parameter 'hmans'");
  ExpectRefused("config --config " + kSmoke + " --set 'scenario=corridor(humans=3)'",
                "unknown scenario 'corridor'; registered: circle_crossing");
  const RunResult bench = Run("bench distributed --what everything");
  EXPECT_EQ(bench.exit_code, 2) << bench.err;
  EXPECT_TRUE(Has(bench.err, "everything not in {push,scaling,e2e,all}")) << bench.err;
}

TEST_F(ConfigCli, ScenariosListsEveryScenarioAndParameterAndDocsMatch) {
  const RunResult r = Run("scenarios");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* want : {"circle_crossing", "open_field", "sudden_stop", "reversal",
                           "stop_ped=0, stop_at=2", "reward_success", "time_limit", "formation2_y",
                           "orca_max_neighbors"}) {
    EXPECT_TRUE(Has(r.out, want)) << want << "\n" << r.out;
  }
  // Defaults in both profiles: reward_success is 100 (paper) and 10 (reference).
  const size_t at = r.out.find("\n  reward_success ");
  ASSERT_NE(at, std::string::npos) << r.out;
  std::istringstream row(r.out.substr(at + 1, r.out.find('\n', at + 1) - at - 1));
  std::string name, paper, reference;
  row >> name >> paper >> reference;
  EXPECT_EQ(paper, "100");
  EXPECT_EQ(reference, "10");
  const RunResult md = Run("scenarios --markdown");
  ASSERT_EQ(md.exit_code, 0) << md.err;
  EXPECT_EQ(ReadFile(std::string(CEMRRL_SOURCE_DIR) + "/docs/scenarios.md"), md.out)
      << "docs/scenarios.md is stale: build/bin/cemrrl scenarios --markdown > docs/scenarios.md";
  ExpectRefused("scenarios --scenario corridor", "unknown scenario 'corridor'");
}

TEST_F(ConfigCli, VersionNamesTheReleaseAndTheRevision) {
  const RunResult r = Run("--version");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("cemrrl 0.", 0), 0u) << r.out;
  // A git checkout (a worktree's .git is a file) names its revision; a tarball only the version.
  const bool git = fs::exists(fs::path(CEMRRL_SOURCE_DIR) / ".git");
  EXPECT_EQ(Has(r.out, " (git "), git) << r.out;
}

TEST_F(ConfigCli, HelpTextsSpellMethodsAsTheCliTakesThem) {
  for (const char* cmd : {"train", "launch", "config"}) {
    const RunResult r = Run(std::string(cmd) + " --help");
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_TRUE(Has(r.out, "cemrrl, mr-sac, cemrrl-att, mr-sac-att, mr-att-rl, eb-pe, nf-pe, nf-eb"))
        << cmd;
    EXPECT_TRUE(Has(r.out, "scenario.humans=7")) << cmd;
    EXPECT_FALSE(Has(r.out, "MR_SAC")) << cmd << ": enum names in --help";
  }
}

}  // namespace
