// One run folder for every mode (README "Run folder"): `train --inproc` and the distributed
// `train` write the same files with the same metrics.csv header; the distributed metrics.csv
// carries the learners' losses and r_int terms; the saved config is `cemrrl config
// --resolved` and loads again; run.txt records how and where the run ran; a folder holding
// a run is refused without --resume, and a resume continues the folder and its numbering.
#include <gtest/gtest.h>

#include <set>

#include "netns_harness.h"
#include "run_cemrrl.h"

namespace cemrrl::testing {
namespace {

using std::chrono::seconds;

const std::string& Smoke() {
  static const std::string path = SourcePath("deploy/configs/smoke.pbtxt");
  return path;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (!l.empty()) out.push_back(l);
  }
  return out;
}

std::string Header(const fs::path& csv) {
  const std::vector<std::string> lines = Lines(ReadText(csv));
  return lines.empty() ? "" : lines[0];
}

double Num(const std::map<std::string, std::string>& row, const std::string& col) {
  const auto it = row.find(col);
  return it == row.end() ? 0.0 : std::atof(it->second.c_str());
}

// The files both modes write (the distributed run adds logs/, status.csv, processes.txt
// and learner_metrics.csv, the learner half of its metrics.csv).
const char* const kCommonFiles[] = {"config.pbtxt", "run.txt",  "metrics.csv",
                                    "summary.txt",  "eval.md",  "eval.csv"};

void ExpectRunFolder(const fs::path& run) {
  for (const char* f : kCommonFiles) EXPECT_TRUE(fs::is_regular_file(run / f)) << run / f;
  bool any_checkpoint = false;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(run / "checkpoints", ec)) {
    any_checkpoint |= e.path().extension() == ".ckpt";
  }
  EXPECT_TRUE(any_checkpoint) << run / "checkpoints";
  auto info = ReadKeyValues(run / "run.txt");
  for (const char* key : {"command", "git_describe", "version", "host", "cpu_model",
                          "cpu_cores", "eigen", "protobuf", "cyclonedds", "spdlog", "compiler",
                          "start_time"}) {
    EXPECT_EQ(info.count(key), 1u) << key << " missing in " << run / "run.txt";
  }
  EXPECT_NE(info["command"].find(" train "), std::string::npos) << info["command"];
  EXPECT_GT(Int(info, "cpu_cores"), 0);
  EXPECT_FALSE(info["host"].empty());
  EXPECT_EQ(info["start_time"].size(), 20u) << info["start_time"];  // 2024-01-02T03:04:05Z
  // The saved config is every field resolved, and `config --resolved` of it is itself.
  const std::string saved = ReadText(run / "config.pbtxt");
  EXPECT_NE(saved.find("validation_episodes: 0"), std::string::npos) << "defaults are written";
  EXPECT_NE(saved.find("# scenario \"circle_crossing(humans=1,profile=paper)\" resolved"),
            std::string::npos);
  EXPECT_NE(saved.find("checkpoint_dir: \"" + (run / "checkpoints").string() + "\""),
            std::string::npos) << saved;
  const fs::path tmp = run.parent_path();
  const RunResult again = Cemrrl("config --resolved --config " + (run / "config.pbtxt").string(), tmp);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(again.out, saved);
}

TEST(RunFolder, InprocAndDistributedWriteTheSameFilesAndColumns) {
  const fs::path dir = FreshDir("runfolder");
  const fs::path runs = dir / "runs";
  const RunResult in = Cemrrl("train --inproc --config " + Smoke() + " --episodes 4 --runs-dir " +
                                  runs.string() + " --run-id inproc", dir);
  ASSERT_EQ(in.exit_code, 0) << in.err;
  TestProcess dist({CEMRRL_BIN, "train", "--config", Smoke(), "--episodes", "6", "--actors", "1",
                    "--run-id", "dist", "--runs-dir", runs.string(), "--domain",
                    std::to_string(TestDomain(41)), "--max-seconds", "40",
                    "--keep-checkpoints", "1"},
                   dir / "dist.log");
  ASSERT_EQ(dist.Wait(seconds(55)), 0) << ReadText(dir / "dist.log");
  ExpectRunFolder(runs / "inproc");
  ExpectRunFolder(runs / "dist");
  EXPECT_TRUE(fs::is_regular_file(runs / "dist" / "learner_metrics.csv"));
  // The learner keeps the launcher's --keep-checkpoints numbered files (smoke: one every 2).
  EXPECT_TRUE(fs::is_regular_file(runs / "dist" / "checkpoints" / "learner-6.ckpt"));
  EXPECT_TRUE(fs::is_regular_file(runs / "dist" / "checkpoints" / "learner-latest.ckpt"));
  EXPECT_FALSE(fs::exists(runs / "dist" / "checkpoints" / "learner-4.ckpt")) << "pruned";
  EXPECT_EQ(ReadKeyValues(runs / "inproc" / "run.txt")["mode"], "inproc");
  EXPECT_EQ(ReadKeyValues(runs / "dist" / "run.txt")["mode"], "distributed");
  EXPECT_EQ(Int(ReadKeyValues(runs / "inproc" / "summary.txt"), "episodes"), 4);

  const std::string header = Header(runs / "inproc" / "metrics.csv");
  EXPECT_EQ(header.rfind("episode,steps,outcome,", 0), 0u) << header;
  EXPECT_EQ(Header(runs / "dist" / "metrics.csv"), header);
  EXPECT_EQ(Header(runs / "dist" / "learner_metrics.csv"), header);
  EXPECT_EQ(ReadCsv(runs / "inproc" / "metrics.csv").size(), 4u);

  // Distributed: every episode joined with the learner's row (CEMRRL, warm-up 1): losses
  // after warm-up, r_int and its terms, beta; the actor's nav_time / afe kept.
  const auto rows = ReadCsv(runs / "dist" / "metrics.csv");
  ASSERT_EQ(rows.size(), 6u);
  std::set<long long> episodes;
  int trained = 0, with_r_int = 0, with_terms = 0;
  for (const auto& r : rows) {
    episodes.insert(std::atoll(r.at("episode").c_str()));
    EXPECT_GT(Num(r, "steps"), 0.0);
    EXPECT_NE(Num(r, "beta"), 0.0) << "the intrinsic learner's beta reaches the row";
    if (Num(r, "ac_updates_episode") > 0) {
      ++trained;
      EXPECT_NE(Num(r, "critic_loss_0"), 0.0);
      EXPECT_NE(Num(r, "actor_loss_0"), 0.0);
      EXPECT_GT(Num(r, "alpha_0"), 0.0);
      EXPECT_GT(Num(r, "ac_lr"), 0.0);
    }
    with_r_int += Num(r, "mean_r_int") != 0.0;
    with_terms += Num(r, "novelty") != 0.0 && Num(r, "entropy_term") != 0.0;
  }
  EXPECT_EQ(episodes, (std::set<long long>{0, 1, 2, 3, 4, 5}));
  EXPECT_GE(trained, 4) << "every episode after the warm-up one trains";
  EXPECT_EQ(with_r_int, 6);
  EXPECT_EQ(with_terms, 6);

  // status.csv says how long each side waited: the learners start before the actor, so the
  // intrinsic learner's cumulative wait for transitions is positive and never decreases.
  double last_wait = -1;
  int intrinsic_rows = 0;
  for (const auto& r : ReadCsv(runs / "dist" / "status.csv")) {
    ASSERT_EQ(r.count("wait_s") + r.count("blocked_s"), 2u);
    EXPECT_GE(Num(r, "blocked_s"), 0.0);
    if (r.at("role") != "learner-intrinsic") continue;
    ++intrinsic_rows;
    EXPECT_GE(Num(r, "wait_s"), last_wait);
    last_wait = Num(r, "wait_s");
  }
  EXPECT_GT(intrinsic_rows, 1);
  EXPECT_GT(last_wait, 0.0);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

TEST(RunFolder, ExistingRunIsRefusedWithoutResumeAndAResumeContinuesIt) {
  const fs::path dir = FreshDir("runfolder_refuse");
  const fs::path run = dir / "run";
  const std::string args = "train --inproc --config " + Smoke() + " --eval-episodes 0";
  ASSERT_EQ(Cemrrl(args + " --episodes 2 --out " + run.string(), dir).exit_code, 0);
  const std::string metrics = ReadText(run / "metrics.csv");
  RunResult r = Cemrrl(args + " --episodes 2 --out " + run.string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("'" + run.string() + "'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
  EXPECT_EQ(ReadText(run / "metrics.csv"), metrics) << "nothing appended";
  EXPECT_FALSE(fs::exists(run / "eval.md")) << "--eval-episodes 0";

  // Resumed without --out: the checkpoint's folder continues, numbering from 2.
  r = Cemrrl("train --inproc --eval-episodes 0 --episodes 4 --resume " +
                 (run / "checkpoints" / "latest.ckpt").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = ReadCsv(run / "metrics.csv");
  ASSERT_EQ(rows.size(), 4u);
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].at("episode"), std::to_string(i));
  const auto info = ReadKeyValues(run / "run.txt");
  EXPECT_EQ(info.count("resume1.start_time"), 1u);
  EXPECT_NE(info.at("resume1.command").find("--resume"), std::string::npos);
  EXPECT_EQ(Int(ReadKeyValues(run / "summary.txt"), "episodes_total"), 4);

  // The distributed run: an existing --run-id folder is refused before anything starts.
  fs::create_directories(dir / "runs" / "taken");
  std::ofstream(dir / "runs" / "taken" / "config.pbtxt") << "seed: 1\n";
  r = Cemrrl("train --config " + Smoke() + " --run-id taken --runs-dir " +
                 (dir / "runs").string() + " --domain " + std::to_string(TestDomain(42)),
             dir);
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find((dir / "runs" / "taken").string()), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "runs" / "taken" / "logs"));
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace cemrrl::testing
