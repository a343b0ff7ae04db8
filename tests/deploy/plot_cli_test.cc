// `cemrrl plot` on tiny synthetic run folders: the SVG holds one line per series, a band
// for a group of seeds, the baseline, a legend entry for each of them; bad input is one
// line on stderr and exit 2.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "run_cemrrl.h"

namespace {

namespace fs = std::filesystem;
using cemrrl::testing::Cemrrl;
using cemrrl::testing::ReadFile;
using cemrrl::testing::RunResult;
using cemrrl::testing::TempDir;

size_t Count(const std::string& s, const std::string& sub) {
  size_t n = 0;
  for (size_t at = s.find(sub); at != std::string::npos; at = s.find(sub, at + 1)) ++n;
  return n;
}

// A `train --inproc` run: `episodes` rows, every one with `outcome`, and a validation.csv.
void WriteInprocRun(const fs::path& dir, int episodes, const std::string& outcome,
                    double validation_success) {
  fs::create_directories(dir);
  std::ofstream m(dir / "metrics.csv");
  m << "episode,steps,outcome,nav_time,afe,ext_return_0,ext_return_1,ext_return_2,"
       "ext_return_sum,mean_r_int\n";
  for (int e = 0; e < episodes; ++e) {
    m << e << ",10," << outcome << ",2.5,0.5,1,1,1," << (outcome == "success" ? 90 : -30)
      << ",0\n";
  }
  std::ofstream v(dir / "validation.csv");
  v << "episode,humans,episodes,success,collision,timeout,nav_time,afe\n";
  for (int e = 10; e <= episodes; e += 10) {
    v << e << ",5,20," << validation_success << ",10.00,0.00,14.1,0.4\n";
  }
}

// A distributed run's metrics.csv (launcher columns, no validation).
void WriteDistributedRun(const fs::path& dir, int episodes) {
  fs::create_directories(dir);
  std::ofstream m(dir / "metrics.csv");
  m << "wall_s,episode,actor,env,actor_episode,outcome,steps,nav_time,afe,return_ext,"
       "return_int,policy_version,version_lag\n";
  for (int e = 0; e < episodes; ++e) {
    m << e * 0.1 << "," << e << ",0,0," << e << "," << (e % 2 ? "timeout" : "collision")
      << ",20,5.0,0.8,-12.5,0.1,3,0\n";
  }
}

class PlotCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir("plot");
    WriteInprocRun(dir_ / "tuned-s1", 40, "success", 80);
    WriteInprocRun(dir_ / "tuned-s2", 30, "collision", 40);
    WriteDistributedRun(dir_ / "dist", 50);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  RunResult Plot(const std::string& args) { return Cemrrl("plot " + args, dir_); }
  std::string Run(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(PlotCli, SeedsOfOneConfigAreOneMeanLineWithABandAndTheBaselineIsDrawn) {
  const std::string svg = (dir_ / "c.svg").string(), csv = (dir_ / "c.csv").string();
  const RunResult r = Plot(Run("tuned-s1") + " " + Run("tuned-s2") + " " + Run("dist") +
                           " --baseline 85.2 --window 10 --out " + svg + " --csv " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string s = ReadFile(svg);
  // Five panels: success, collision, return, AFE, validation success.
  EXPECT_EQ(Count(s, "class=\"panel\""), 5u);
  // The two seeds are one series (the name without -s<N>), the distributed run another.
  EXPECT_EQ(Count(s, "class=\"series\" data-label=\"tuned (2 seeds)\""), 5u);
  EXPECT_EQ(Count(s, "class=\"series\" data-label=\"dist\""), 4u) << "it has no validation";
  EXPECT_EQ(Count(s, "class=\"band\" data-label=\"tuned (2 seeds)\""), 5u);
  EXPECT_EQ(Count(s, "class=\"band\" data-label=\"dist\""), 0u);
  // A number is a success rate: on the success and validation panels.
  EXPECT_EQ(Count(s, "class=\"baseline\" data-label=\"baseline\""), 2u);
  // The legend has exactly what is drawn, once each.
  EXPECT_EQ(Count(s, "class=\"legend-entry\""), 3u);
  EXPECT_EQ(Count(s, "<text class=\"legend\" x=\""), 3u);
  EXPECT_NE(s.find(">tuned (2 seeds)</text>"), std::string::npos);
  EXPECT_NE(s.find(">baseline</text>"), std::string::npos);
  EXPECT_NE(s.find("band: min–max over seeds"), std::string::npos);
  EXPECT_NE(s.find(">100%</text>"), std::string::npos);
  EXPECT_EQ(Count(s, "<g"), Count(s, "</g>"));
  // Mean of all-success and all-collision over the 30 episodes both have, at every point.
  const std::string c = ReadFile(csv);
  EXPECT_NE(c.find("\"tuned\",2,30,50,50,30,0.5\n"), std::string::npos) << c;
  EXPECT_EQ(c.find("\"tuned\",2,31,"), std::string::npos) << "drawn past the shorter seed";
  EXPECT_NE(c.find("\"dist\",1,50,0,50,-12.5,0.8\n"), std::string::npos) << c;
}

TEST_F(PlotCli, LabelsGroupExplicitlyAndSeparateDrawsEveryRunAlone) {
  const std::string svg = (dir_ / "s.svg").string();
  RunResult r = Plot(Run("tuned-s1") + " " + Run("tuned-s2") + " --separate --out " + svg);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string s = ReadFile(svg);
  EXPECT_GT(Count(s, "data-label=\"tuned-s1\""), 0u);
  EXPECT_GT(Count(s, "data-label=\"tuned-s2\""), 0u);
  EXPECT_EQ(Count(s, "class=\"band\""), 0u);
  EXPECT_EQ(s.find("band:"), std::string::npos) << "no band, no band note";

  r = Plot("'MR-SAC=" + Run("tuned-s1") + "," + Run("dist") + "' --band ci95 --out " + svg);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  s = ReadFile(svg);
  EXPECT_EQ(Count(s, "class=\"series\" data-label=\"MR-SAC (2 seeds)\""), 4u);
  EXPECT_NE(s.find("band: 95% CI"), std::string::npos);
}

// config.pbtxt (written by train and launch) decides: the same config but for the seed is
// one series, another algorithm is another, whatever the folder names.
TEST_F(PlotCli, RunsWithAConfigGroupByIt) {
  for (const char* name : {"first", "second", "third"}) WriteInprocRun(dir_ / name, 20, "success", 50);
  std::ofstream(dir_ / "first" / "config.pbtxt") << "seed: 1\nrun_id: \"first\"\n";
  std::ofstream(dir_ / "second" / "config.pbtxt") << "seed: 2\nrun_id: \"second\"\n";
  std::ofstream(dir_ / "third" / "config.pbtxt") << "seed: 3\nalgorithm: MR_SAC\n";
  const std::string svg = (dir_ / "g.svg").string();
  const RunResult r = Plot(Run("first") + " " + Run("second") + " " + Run("third") + " --out " + svg);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string s = ReadFile(svg);
  EXPECT_EQ(Count(s, "class=\"series\" data-label=\"first (2 seeds)\""), 5u) << s;
  EXPECT_EQ(Count(s, "class=\"series\" data-label=\"third\""), 5u);
  EXPECT_EQ(Count(s, "class=\"legend-entry\""), 2u);
}

TEST_F(PlotCli, ABaselineCsvGivesSuccessCollisionAndAfeLines) {
  const fs::path eval = dir_ / "eval.csv";
  std::ofstream(eval) << "method,humans,episodes,success_pct,success_pct_ci95,collision_pct,"
                         "collision_pct_ci95,timeout_pct,timeout_pct_ci95,nav_time_s,"
                         "nav_time_s_ci95,afe_m,afe_m_ci95\n"
                         "ORCA-formation,9,1000,44.6,3,29.5,2,5,1,15,0.1,0.6,0.01\n"
                         "ORCA-formation,5,1000,85.2,2,9.1,1,5.7,1,14.96,0.1,0.506,0.01\n";
  const std::string svg = (dir_ / "b.svg").string();
  // The runs validated with 5 pedestrians: that row, not the first.
  const RunResult r = Plot(Run("tuned-s1") + " --baseline " + eval.string() + " --out " + svg);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string s = ReadFile(svg);
  EXPECT_EQ(Count(s, "class=\"baseline\" data-label=\"ORCA-formation, 5 pedestrians\""), 4u);
}

TEST_F(PlotCli, SeveralReferencesEachGetTheirLinesAndLabels) {
  const fs::path oracle = dir_ / "oracle.csv";
  // As eval.csv writes it: the method's name has commas in it, so it is quoted.
  std::ofstream(oracle) << "method,humans,episodes,success_pct,collision_pct,afe_m\n"
                           "\"Oracle (privileged, H 20, \"\"N\"\" 256x3)\",5,1000,99.9,0.1,0.46\n";
  const std::string svg = (dir_ / "refs.svg").string();
  const RunResult r = Plot(Run("tuned-s1") + " --baseline 85.2 --baseline " + oracle.string() +
                           " --baseline-label 'the baseline' --baseline-label 'the oracle' --out " +
                           svg);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string s = ReadFile(svg);
  // Success on the training and the validation panels; the oracle also collision and AFE.
  EXPECT_EQ(Count(s, "class=\"baseline\" data-label=\"the baseline\""), 2u);
  EXPECT_EQ(Count(s, "class=\"baseline\" data-label=\"the oracle\""), 4u);
  const RunResult extra = Plot(Run("tuned-s1") + " --baseline 85.2 --baseline-label a "
                               "--baseline-label b --out " + svg);
  EXPECT_EQ(extra.exit_code, 2);
  EXPECT_NE(extra.err.find("--baseline-label: 2 labels for 1 --baseline lines"), std::string::npos)
      << extra.err;
}

// A run still training: its last row is half written (no newline yet) and is left out.
TEST_F(PlotCli, ARowBeingWrittenIsNotAnError) {
  std::ofstream(dir_ / "tuned-s1" / "metrics.csv", std::ios::app) << "40,10,succ";
  const std::string csv = (dir_ / "w.csv").string();
  const RunResult r = Plot(Run("tuned-s1") + " --window 10 --out " + (dir_ / "w.svg").string() +
                           " --csv " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadFile(csv).find("\"tuned\",1,40,100,"), std::string::npos) << ReadFile(csv);
  EXPECT_EQ(ReadFile(csv).find("\"tuned\",1,41,"), std::string::npos);
}

TEST_F(PlotCli, BadInputIsOneLineAndExitTwo) {
  auto refused = [&](const std::string& args, const std::string& want) {
    const RunResult r = Plot(args + " --out " + (dir_ / "x.svg").string());
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(want), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "x.svg")) << args;
  };
  refused(Run("nowhere"), "run '" + Run("nowhere") + "': no such folder");
  fs::create_directories(dir_ / "empty");
  refused(Run("empty"), "no metrics.csv");
  std::ofstream(dir_ / "tuned-s2" / "metrics.csv", std::ios::app) << "31,10,success,2.5\n";
  refused(Run("tuned-s2"), "metrics.csv line 32: 4 fields, the header has 10");
  fs::create_directories(dir_ / "old");
  std::ofstream(dir_ / "old" / "metrics.csv") << "episode,outcome,afe\n0,success,0.1\n";
  refused(Run("old"), "no column 'ext_return_sum' or 'return_ext'");
  refused(Run("dist") + " --baseline 185", "[0, 100]");
  refused(Run("dist") + " --band wide", "valid: minmax, ci95, none");
  // A folder where the baseline CSV should be used to abort (the stream read threw).
  refused(Run("dist") + " --baseline " + (dir_ / "empty").string(), "is a directory");
  // An --out that is a folder fails at the rename, and leaves no temporary beside it.
  fs::create_directories(dir_ / "taken.svg");
  const RunResult taken = Plot(Run("dist") + " --out " + (dir_ / "taken.svg").string());
  EXPECT_NE(taken.exit_code, 0) << taken.err;
  EXPECT_NE(taken.err.find("taken.svg"), std::string::npos) << taken.err;
  EXPECT_FALSE(fs::exists(dir_ / "taken.svg.tmp"));
  const RunResult none = Plot("");
  EXPECT_EQ(none.exit_code, 2);
}

}  // namespace
