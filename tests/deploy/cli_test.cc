// `cemrrl eval --baseline`, `render`, `bench sim` run as a user would: exit codes, stdout,
// files.
#include <cstring>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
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

// The rest of the table row of r's output that starts with `label` (empty, and a failure,
// when there is none).
std::string RowAfter(const RunResult& r, const std::string& label) {
  const size_t at = r.out.find(label);
  EXPECT_NE(at, std::string::npos) << label << " in\n" << r.out;
  if (at == std::string::npos) return "";
  const size_t start = at + label.size();
  return r.out.substr(start, r.out.find('\n', start) - start);
}

TEST(CliTest, EvalBaselinePrintsOneRowPerPedestrianCountAndWritesFiles) {
  const fs::path dir = TempDir("eval");
  const RunResult r = Cemrrl("eval --baseline --humans 5,7 --episodes 6 --out " +
                                 (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| ORCA-formation | 5 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| ORCA-formation | 7 |"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("| ORCA-formation | 9 |"), std::string::npos) << r.out;
  // The progress line reached the total.
  EXPECT_NE(r.err.find("12/12 episodes"), std::string::npos) << r.err;
  const std::string md = ReadFile(dir / "out" / "eval.md");
  EXPECT_NE(md.find("| ORCA-formation | 5 |"), std::string::npos);
  const std::string csv = ReadFile(dir / "out" / "eval.csv");
  int lines = 0;
  for (char c : csv) lines += c == '\n';
  EXPECT_EQ(lines, 3) << csv;  // header + 2 rows
  // A second table into the same folder would replace this one: refused, unless --force.
  const RunResult again = Cemrrl("eval --baseline --humans 5 --episodes 2 --out " +
                                     (dir / "out").string(), dir);
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.err.find("already holds an eval.md"), std::string::npos) << again.err;
  EXPECT_EQ(ReadFile(dir / "out" / "eval.md"), md);
  const RunResult forced = Cemrrl("eval --baseline --humans 5 --episodes 2 --force --out " +
                                      (dir / "out").string(), dir);
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_EQ(ReadFile(dir / "out" / "eval.md").find("| ORCA-formation | 7 |"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CliTest, PerceivedBaselineIsItsOwnRowAndLosesWithoutTheTruth) {
  // The controller on each robot's noisy perception against the privileged one, on the same
  // test episodes: its own row, and noise-free it would be the same row.
  const fs::path dir = TempDir("eval_perceived");
  const RunResult r = Cemrrl("eval --baseline --perceived-baseline --humans 5 --episodes 200", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const size_t truth = r.out.find("| ORCA-formation | 5 | 200 |");
  const size_t perceived = r.out.find("| ORCA-formation (perceived) | 5 | 200 |");
  ASSERT_NE(truth, std::string::npos) << r.out;
  ASSERT_NE(perceived, std::string::npos) << r.out;
  const auto success = [&](size_t at) {
    const size_t start = r.out.find("| 200 |", at) + std::strlen("| 200 |");
    return std::stod(r.out.substr(start, r.out.find('|', start) - start));
  };
  EXPECT_LT(success(perceived), success(truth));
  const RunResult exact = Cemrrl("eval --baseline --perceived-baseline --humans 5 --episodes 20 "
                                 "--scenario 'circle_crossing(obs_noise=0)'", dir);
  ASSERT_EQ(exact.exit_code, 0) << exact.err;
  EXPECT_EQ(RowAfter(exact, "| ORCA-formation |"),
            RowAfter(exact, "| ORCA-formation (perceived) |"));
  fs::remove_all(dir);
}

// --controller-* change the scripted controller of both baseline rows, which name it; noise
// free, the two rows agree again, and they differ from the paper's controller. Without a
// baseline row to change, the flags are refused.
TEST(CliTest, TheBaselinesControllerCanBeChangedAndItsRowsSaySo) {
  const fs::path dir = TempDir("eval_controller");
  const std::string exact = " --humans 5 --episodes 20 --scenario 'circle_crossing(obs_noise=0)'";
  const RunResult paper = Cemrrl("eval --baseline" + exact, dir);
  const RunResult changed =
      Cemrrl("eval --baseline --perceived-baseline --controller-full-avoidance "
             "--controller-human-margin 0.2" + exact, dir);
  ASSERT_EQ(paper.exit_code, 0) << paper.err;
  ASSERT_EQ(changed.exit_code, 0) << changed.err;
  const std::string truth = RowAfter(changed, "| ORCA-formation (full avoidance, margin 0.2) |");
  EXPECT_EQ(truth, RowAfter(changed, "| ORCA-formation (perceived, full avoidance, margin 0.2) |"));
  EXPECT_NE(truth, RowAfter(paper, "| ORCA-formation |"));
  const RunResult alone = Cemrrl("eval --controller-full-avoidance --humans 5 --episodes 2", dir);
  EXPECT_EQ(alone.exit_code, 2);
  EXPECT_NE(alone.err.find("--controller-full-avoidance"), std::string::npos) << alone.err;
  fs::remove_all(dir);
}

// --perceived-self-along-heading changes how the perceived controller's filter tracks the
// robot: its row says so and plays otherwise; without a filter to change it is refused.
TEST(CliTest, ThePerceivedControllersFilterCanTakeTheRobotAlongItsHeading) {
  const fs::path dir = TempDir("eval_along_heading");
  const std::string filter = "eval --perceived-baseline --perceived-filter 0.2 --humans 5 "
                             "--episodes 40";
  const RunResult measured = Cemrrl(filter, dir);
  const RunResult along = Cemrrl(filter + " --perceived-self-along-heading", dir);
  ASSERT_EQ(measured.exit_code, 0) << measured.err;
  ASSERT_EQ(along.exit_code, 0) << along.err;
  EXPECT_NE(RowAfter(measured, "| ORCA-formation (perceived, filter 0.2) |"),
            RowAfter(along, "| ORCA-formation (perceived, filter 0.2, self along heading) |"));
  const RunResult unfiltered =
      Cemrrl("eval --perceived-baseline --perceived-self-along-heading --humans 5 --episodes 2",
             dir);
  EXPECT_EQ(unfiltered.exit_code, 2);
  EXPECT_NE(unfiltered.err.find("--perceived-self-along-heading"), std::string::npos)
      << unfiltered.err;
  fs::remove_all(dir);
}

TEST(CliTest, EvalIsDeterministicForASeed) {
  const fs::path dir = TempDir("eval_det");
  const RunResult a = Cemrrl("eval --baseline --humans 5 --episodes 4 --seed 77", dir);
  const RunResult b = Cemrrl("eval --baseline --humans 5 --episodes 4 --seed 77", dir);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(a.out, b.out);
  fs::remove_all(dir);
}

TEST(CliTest, AMistypedFlagGetsTheNearestNameAndExitsTwo) {
  const fs::path dir = TempDir("cli_typo");
  const RunResult r = Cemrrl("train --config deploy/configs/smoke.pbtxt --episode 3", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "cemrrl train: unknown flag '--episode'; did you mean '--episodes'?\n");
  const RunResult far = Cemrrl("eval --zzzzzzzz", dir);
  EXPECT_EQ(far.exit_code, 2);
  EXPECT_EQ(far.err, "cemrrl eval: unknown flag '--zzzzzzzz'\n");
  fs::remove_all(dir);
}

TEST(CliTest, EveryHelpEndsWithAnExample) {
  const fs::path dir = TempDir("cli_help");
  for (const char* command : {"actor", "bench", "config", "eval", "export", "launch", "learner",
                              "plot", "policy", "render", "scenarios", "security", "train"}) {
    const RunResult r = Cemrrl(std::string(command) + " --help", dir);
    EXPECT_EQ(r.exit_code, 0) << command;
    const size_t at = r.out.rfind("Example:\n  cemrrl " + std::string(command) + " ");
    ASSERT_NE(at, std::string::npos) << command << ": " << r.out;
    EXPECT_EQ(r.out.find('\n', r.out.find('\n', at) + 1), r.out.size() - 1) << command;
  }
  fs::remove_all(dir);
}

TEST(CliTest, PolicyInfoSaysWhatTheRobotMustFeedAndRefusesADamagedFile) {
  const fs::path dir = TempDir("policy_info");
  const std::string src = CEMRRL_SOURCE_DIR;
  const RunResult att = Cemrrl("policy info " + src + "/deploy/policies/cemrrl-att-along-heading.policy", dir);
  ASSERT_EQ(att.exit_code, 0) << att.err;
  EXPECT_NE(att.out.find("9 + R * 10 values"), std::string::npos) << att.out;
  EXPECT_NE(att.out.find("tracked estimates: gain 0.2, prediction measured_velocity"),
            std::string::npos) << att.out;
  EXPECT_NE(att.out.find("clip(controller + 0.5 * output"), std::string::npos) << att.out;
  EXPECT_NE(att.out.find("ActOnController"), std::string::npos) << att.out;
  const RunResult mlp =
      Cemrrl("policy info " + src + "/tests/fixtures/policies/mr-sac-crowd.policy --header", dir);
  ASSERT_EQ(mlp.exit_code, 0) << mlp.err;
  EXPECT_NE(mlp.out.find("exactly 79 values"), std::string::npos) << mlp.out;
  EXPECT_NE(mlp.out.find("none: the output is the action"), std::string::npos) << mlp.out;
  EXPECT_NE(mlp.out.find("\n  format_version=1\n"), std::string::npos) << mlp.out;
  // The first 2,000 bytes of a real file: its header and part of its weights.
  const std::string whole = ReadFile(src + "/deploy/policies/cemrrl-att-along-heading.policy");
  const fs::path cut = dir / "cut.policy";
  std::ofstream(cut, std::ios::binary) << whole.substr(0, 2000);
  const RunResult bad = Cemrrl("policy info " + cut.string(), dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_NE(bad.err.find(cut.string()), std::string::npos) << bad.err;
  EXPECT_TRUE(bad.out.empty()) << bad.out;
  fs::remove_all(dir);
}

TEST(CliTest, EvalTakesTheScenarioGrammarOfEveryCommandAndRefusesOnlyADisagreement) {
  const fs::path dir = TempDir("eval_spec");
  // humans= inside the spec stands for --humans ("given twice" before).
  const RunResult spec = Cemrrl("eval --baseline --scenario 'circle_crossing(humans=3)' --episodes 4", dir);
  ASSERT_EQ(spec.exit_code, 0) << spec.err;
  EXPECT_NE(spec.out.find("| ORCA-formation | 3 | 4 |"), std::string::npos) << spec.out;
  EXPECT_EQ(spec.out.find("| ORCA-formation | 5 |"), std::string::npos) << spec.out;
  // The same count twice agrees, and plays the same episodes.
  const RunResult same = Cemrrl("eval --baseline --scenario 'circle_crossing(humans=3,profile=paper)' "
                                "--humans 3 --profile paper --episodes 4", dir);
  ASSERT_EQ(same.exit_code, 0) << same.err;
  EXPECT_EQ(RowAfter(same, "| ORCA-formation | 3 |"), RowAfter(spec, "| ORCA-formation | 3 |"));
  const RunResult clash = Cemrrl("eval --baseline --scenario 'circle_crossing(humans=3)' --humans 5", dir);
  EXPECT_EQ(clash.exit_code, 2);
  EXPECT_EQ(clash.err, "cemrrl eval: --scenario 'circle_crossing(humans=3)' says humans=3 and "
                       "--humans 5: give the count once\n");
  const RunResult profile = Cemrrl("eval --baseline --scenario 'sudden_stop(profile=reference)' "
                                   "--profile paper", dir);
  EXPECT_EQ(profile.exit_code, 2);
  EXPECT_NE(profile.err.find("says profile=reference and --profile paper"), std::string::npos)
      << profile.err;
  fs::remove_all(dir);
}

TEST(CliTest, BadScenarioExitsTwoNamingIt) {
  const fs::path dir = TempDir("bad_scenario");
  const RunResult r = Cemrrl("render --baseline --scenario 'no_such_place(humans=5)' --out " +
                                 (dir / "x.svg").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no_such_place"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.svg"));
  fs::remove_all(dir);
}

// The last pedestrian count's scenario is refused before the first count is played and
// before --out is created.
TEST(CliTest, EvalChecksEveryScenarioBeforePlaying) {
  const fs::path dir = TempDir("eval_scenario");
  // Pedestrian 6 exists among 9, not among 5.
  const RunResult r = Cemrrl("eval --baseline --scenario 'circle_crossing(stop_ped=6)' --humans "
                             "9,5 --episodes 1000 --out " + (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("stop_ped=6 is not -1 or a pedestrian index"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "") << "nothing was played";
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(CliTest, BadHumansListExitsTwoNamingTheEntry) {
  const fs::path dir = TempDir("bad_humans");
  const RunResult r = Cemrrl("eval --baseline --humans 5,x7 --episodes 2", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--humans"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("x7"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

TEST(CliTest, UnwritableOutExitsTwo) {
  const fs::path dir = TempDir("bad_out");
  std::ofstream(dir / "file") << "x";  // a file where a directory is needed
  const RunResult r = Cemrrl("eval --baseline --humans 5 --episodes 2 --out " +
                                 (dir / "file" / "sub").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

TEST(CliTest, RenderWritesAnSvgWithTheOutcomeInTheTitle) {
  const fs::path dir = TempDir("render");
  const fs::path svg = dir / "ep.svg";
  const RunResult r = Cemrrl("render --baseline --scenario 'circle_crossing(humans=5)' --seed 3 "
                             "--stop-ped 1 --stop-at 2.5 --out " + svg.string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = ReadFile(svg);
  EXPECT_EQ(text.rfind("<svg", 0), 0u) << text.substr(0, 80);
  EXPECT_NE(text.find("ORCA-formation"), std::string::npos);
  EXPECT_NE(text.find("stop_ped=1"), std::string::npos);
  EXPECT_NE(text.find("AFE"), std::string::npos);
  EXPECT_NE(text.find("seed 3"), std::string::npos);
  // The stopping pedestrian is marked where it stopped, and the legend says so.
  EXPECT_NE(text.find("p1 stops, t = 2.5 s"), std::string::npos);
  EXPECT_NE(text.find(">pedestrian stops</text>"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CliTest, RenderDrawsAPolicyFileAndRefusesAMissingOne) {
  const fs::path dir = TempDir("render_policy");
  const fs::path svg = dir / "ep.svg";
  const std::string file =
      std::string(CEMRRL_SOURCE_DIR) + "/deploy/policies/mr-sac-att-along-heading.policy";
  const RunResult r = Cemrrl("render --policy " + file + " --seed 3 --out " + svg.string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(", AFE "), std::string::npos) << r.out;
  EXPECT_NE(ReadFile(svg).find("MR-SAC-Att"), std::string::npos);
  // The same episode twice: a file plays deterministically.
  const RunResult again = Cemrrl("render --policy " + file + " --seed 3 --out " + svg.string(), dir);
  EXPECT_EQ(again.out, r.out);
  const RunResult missing = Cemrrl("render --policy " + (dir / "none.policy").string(), dir);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("none.policy"), std::string::npos) << missing.err;
  const RunResult two = Cemrrl("render --baseline --policy " + file, dir);
  EXPECT_EQ(two.exit_code, 2);
  EXPECT_NE(two.err.find("exactly one of"), std::string::npos) << two.err;
  fs::remove_all(dir);
}

TEST(CliTest, BenchSimPrintsARowPerPedestrianCount) {
  const fs::path dir = TempDir("bench");
  const RunResult r = Cemrrl("bench sim --humans 0,5 --seconds 0.05", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\n| 0 | "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n| 5 | "), std::string::npos) << r.out;
  const RunResult bad = Cemrrl("bench no_such_suite", dir);
  EXPECT_EQ(bad.exit_code, 2);
  fs::remove_all(dir);
}

}  // namespace
