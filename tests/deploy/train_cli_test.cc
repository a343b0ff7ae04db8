// `cemrrl train --inproc` and `cemrrl eval --checkpoint` run as a user would: metrics and
// checkpoints are written, --resume continues the same run, SIGINT checkpoints and exits
// cleanly, bad configs and corrupt checkpoints exit 2 with a one-line message.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "run_cemrrl.h"

namespace {

namespace fs = std::filesystem;
using cemrrl::testing::Cemrrl;
using cemrrl::testing::ReadFile;
using cemrrl::testing::RunResult;
using cemrrl::testing::TempDir;

const std::string kSmoke = std::string(CEMRRL_SOURCE_DIR) + "/deploy/configs/smoke.pbtxt";

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) out.push_back(line);
  return out;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}

// Every column of a metrics row except the wall-clock timings (header "*_seconds").
std::vector<std::string> WithoutTimings(const std::string& header, const std::string& line) {
  const std::vector<std::string> names = Split(header), cells = Split(line);
  std::vector<std::string> out;
  for (size_t i = 0; i < cells.size(); ++i) {
    const std::string& n = i < names.size() ? names[i] : std::string();
    if (n.size() < 8 || n.compare(n.size() - 8, 8, "_seconds") != 0) out.push_back(cells[i]);
  }
  return out;
}

TEST(TrainCli, TrainWritesMetricsAndCheckpointsThatEvalLoads) {
  const fs::path dir = TempDir("train");
  const RunResult t = Cemrrl("train --inproc --config " + kSmoke +
                                 " --episodes 4 --checkpoint-every 2 --out " +
                                 (dir / "run").string(), dir);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const std::vector<std::string> rows = Lines(ReadFile(dir / "run" / "metrics.csv"));
  ASSERT_EQ(rows.size(), 5u);  // header + one row per episode
  EXPECT_EQ(rows[0].rfind("episode,steps,outcome,", 0), 0u);
  EXPECT_EQ(rows[4].rfind("3,", 0), 0u);
  EXPECT_TRUE(fs::exists(dir / "run" / "checkpoints" / "ckpt-2.ckpt"));
  EXPECT_TRUE(fs::exists(dir / "run" / "checkpoints" / "ckpt-4.ckpt"));
  EXPECT_NE(t.err.find("ep 4/4"), std::string::npos) << t.err;
  EXPECT_NE(ReadFile(dir / "run" / "config.pbtxt").find("run_id: \"smoke\""), std::string::npos);

  const std::string ckpt = (dir / "run" / "checkpoints" / "latest.ckpt").string();
  const RunResult e = Cemrrl("eval --checkpoint " + ckpt + " --baseline --humans 1,2 --episodes 3",
                             dir);
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NE(e.out.find("| CEMRRL | 1 | 3 |"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("| CEMRRL | 2 | 3 |"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("| ORCA-formation | 2 | 3 |"), std::string::npos) << e.out;
  fs::remove_all(dir);
}

// An ablation of CEMRRL-Att is named apart from the same ablation of CEMRRL, so that a table
// over seeds never averages the two.
TEST(TrainCli, AnAblationOfCemrrlAttIsNamedApartFromCemrrls) {
  const fs::path dir = TempDir("train-ablation-att");
  for (const std::string algo : {"nf-eb", "cemrrl-att --set ablation=NF_EB"}) {
    const RunResult t = Cemrrl("train --inproc --config " + kSmoke + " --algo " + algo +
                                   " --episodes 2 --eval-episodes 0 --out " +
                                   (dir / "run").string(), dir);
    ASSERT_EQ(t.exit_code, 0) << t.err;
    const RunResult e = Cemrrl("eval --runs " + (dir / "run").string() + " --humans 1 --episodes 1",
                               dir);
    ASSERT_EQ(e.exit_code, 0) << e.err;
    const bool attention = algo != "nf-eb";
    EXPECT_EQ(e.out.find("| NF-EB-Att | 1 | 1 |") != std::string::npos, attention) << e.out;
    EXPECT_EQ(e.out.find("| NF-EB | 1 | 1 |") != std::string::npos, !attention) << e.out;
    fs::remove_all(dir / "run");
  }
  fs::remove_all(dir);
}

// MR-Att-RL through the same commands: metrics carry epsilon in alpha_<i> and the TD loss in
// critic_loss_<i>, eval reads its checkpoint (greedy Q-policies), export refuses it in one
// line, and a SAC-only field is refused for it.
TEST(TrainCli, MrAttRlTrainsEvaluatesAndIsRefusedByExport) {
  const fs::path dir = TempDir("dqn");
  const RunResult t = Cemrrl("train --inproc --config " + kSmoke +
                                 " --algo mr-att-rl --episodes 4 --checkpoint-every 2 --out " +
                                 (dir / "run").string(), dir);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const std::vector<std::string> rows = Lines(ReadFile(dir / "run" / "metrics.csv"));
  ASSERT_EQ(rows.size(), 5u);
  const std::vector<std::string> names = Split(rows[0]);
  const auto column = [&](const std::string& name) {
    return static_cast<size_t>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  ASSERT_LT(column("alpha_0"), names.size());
  EXPECT_EQ(Split(rows[1])[column("alpha_0")], "0.5");       // epsilon_start, version 0
  EXPECT_EQ(Split(rows[1])[column("critic_loss_0")], "0");   // warm-up: no update yet
  EXPECT_NE(Split(rows[4])[column("critic_loss_0")], "0");   // the TD loss
  EXPECT_EQ(Split(rows[4])[column("actor_loss_0")], "0");
  EXPECT_NE(ReadFile(dir / "run" / "config.pbtxt").find("algorithm: MR_ATT_RL"), std::string::npos);

  const std::string ckpt = (dir / "run" / "checkpoints" / "latest.ckpt").string();
  const RunResult e = Cemrrl("eval --checkpoint " + ckpt + " --humans 1,3 --episodes 3", dir);
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NE(e.out.find("| MR-Att-RL | 1 | 3 |"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("| MR-Att-RL | 3 | 3 |"), std::string::npos) << e.out;

  const RunResult x = Cemrrl("export --checkpoint " + ckpt + " --out " + (dir / "t.policy").string(),
                             dir);
  EXPECT_EQ(x.exit_code, 2);
  EXPECT_NE(x.err.find("an MR-Att-RL checkpoint"), std::string::npos) << x.err;
  EXPECT_FALSE(fs::exists(dir / "t.policy"));

  const RunResult bad = Cemrrl("train --inproc --config " + kSmoke +
                                   " --algo mr-att-rl --set sac.tau=0.01 --out " +
                                   (dir / "bad").string(), dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("field sac.tau: does not apply to MR_ATT_RL"), std::string::npos)
      << bad.err;
  fs::remove_all(dir);
}

TEST(TrainCli, ResumeContinuesTheSameRun) {
  // Warm-up 1: the learners update from episode 1 on, so the checkpoint at episode 3 holds
  // trained networks, Adam moments and non-empty replays; the resumed run must reproduce the
  // uninterrupted one in every column (returns, r_int, losses, temperatures), timings aside.
  const fs::path dir = TempDir("resume");
  const std::string common = " --set train.episodes=1000 --set train.warmup_episodes=1";
  const RunResult a = Cemrrl("train --inproc --config " + kSmoke + common + " --episodes 6 --out " +
                                 (dir / "a").string(), dir);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const RunResult b1 = Cemrrl("train --inproc --config " + kSmoke + common +
                                  " --episodes 3 --out " + (dir / "b").string(), dir);
  ASSERT_EQ(b1.exit_code, 0) << b1.err;
  const RunResult b2 = Cemrrl("train --inproc --resume " +
                                  (dir / "b" / "checkpoints" / "latest.ckpt").string() +
                                  " --episodes 6 --out " + (dir / "b").string(), dir);
  ASSERT_EQ(b2.exit_code, 0) << b2.err;
  EXPECT_EQ(b2.err.find("no replay contents"), std::string::npos) << b2.err;
  const std::vector<std::string> ra = Lines(ReadFile(dir / "a" / "metrics.csv"));
  const std::vector<std::string> rb = Lines(ReadFile(dir / "b" / "metrics.csv"));
  ASSERT_EQ(ra.size(), 7u);
  ASSERT_EQ(rb.size(), 7u);  // the resumed run appended episodes 3 to 5
  EXPECT_EQ(ra[0], rb[0]);
  const std::vector<std::string> last = Split(ra[6]);
  const std::vector<std::string> names = Split(ra[0]);
  ASSERT_EQ(last.size(), names.size());
  EXPECT_NE(last[13], "0") << "episode 5 ran no actor-critic updates";  // ac_updates_episode
  for (size_t i = 1; i < ra.size(); ++i) {
    EXPECT_EQ(WithoutTimings(ra[0], ra[i]), WithoutTimings(ra[0], rb[i])) << "row " << i;
  }
  fs::remove_all(dir);
}

TEST(TrainCli, SigintWritesAFinalCheckpointAndExitsZero) {
  const fs::path dir = TempDir("sigint");
  const std::string out = (dir / "run").string();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string err = (dir / "stderr.txt").string();
    ::freopen(err.c_str(), "w", stderr);
    ::execl(CEMRRL_BIN, CEMRRL_BIN, "train", "--inproc", "--config", kSmoke.c_str(),
            "--episodes", "1000000", "--checkpoint-every", "0", "--out", out.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until a few episodes are in the metrics file, then interrupt.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (Lines(ReadFile(dir / "run" / "metrics.csv")).size() < 4 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << ReadFile(dir / "stderr.txt");
  const size_t episodes = Lines(ReadFile(dir / "run" / "metrics.csv")).size() - 1;
  EXPECT_TRUE(fs::exists(dir / "run" / "checkpoints" / ("ckpt-" + std::to_string(episodes) +
                                                        ".ckpt")))
      << episodes;
  fs::remove_all(dir);
}

// Two seeds of one method, evaluated together (--runs and --checkpoint alike): one row over
// seeds per pedestrian count, the per-seed rows under it, eval-per-seed.csv; a run folder
// without a checkpoint is refused in one line.
TEST(TrainCli, EvalOfSeveralSeedsGivesTheMeanOverSeeds) {
  const fs::path dir = TempDir("seeds");
  for (const char* seed : {"1", "2"}) {
    const RunResult t = Cemrrl("train --inproc --config " + kSmoke + " --algo mr-sac --set seed=" +
                               seed + " --episodes 3 --out " + (dir / ("s" + std::string(seed))).string(),
                               dir);
    ASSERT_EQ(t.exit_code, 0) << t.err;
  }
  const RunResult e = Cemrrl("eval --runs " + (dir / "s1").string() + " --checkpoint " +
                             (dir / "s2" / "checkpoints" / "latest.ckpt").string() +
                             " --humans 1,2 --episodes 3 --out " + (dir / "eval").string(), dir);
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NE(e.out.find("| MR-SAC, 2 seeds | 1 | 3 |"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("| MR-SAC, 2 seeds | 2 | 3 |"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("CI across seeds"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("s1/checkpoints/latest.ckpt] | 1 |"), std::string::npos) << e.out;
  EXPECT_EQ(Lines(ReadFile(dir / "eval" / "eval.csv")).size(), 3u);
  EXPECT_EQ(Lines(ReadFile(dir / "eval" / "eval-per-seed.csv")).size(), 5u);
  const RunResult missing = Cemrrl("eval --runs " + dir.string(), dir);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("no checkpoint with a policy"), std::string::npos) << missing.err;
  fs::remove_all(dir);
}

// A learner whose update goes non-finite (here: a learning rate that overflows float) stops
// at once with a non-zero exit naming the divergence; nothing after it is checkpointed, so
// latest.ckpt is still the last good one and eval loads it.
TEST(TrainCli, DivergedLearnerExitsNonZeroAndKeepsTheLastGoodCheckpoint) {
  const fs::path dir = TempDir("diverge");
  const std::string out = (dir / "run").string();
  const RunResult t = Cemrrl("train --inproc --config " + kSmoke +
                                 " --algo mr-sac --set train.warmup_episodes=2"
                                 " --set step_size.base=1e300 --episodes 6"
                                 " --checkpoint-every 2 --out " + out, dir);
  EXPECT_NE(t.exit_code, 0);
  EXPECT_NE(t.err.find("diverged at episode 2"), std::string::npos) << t.err;
  EXPECT_NE(t.err.find("non-finite parameters"), std::string::npos) << t.err;
  EXPECT_TRUE(fs::exists(dir / "run" / "checkpoints" / "ckpt-2.ckpt"));
  EXPECT_FALSE(fs::exists(dir / "run" / "checkpoints" / "ckpt-3.ckpt"));
  const RunResult e = Cemrrl("eval --checkpoint " + out + "/checkpoints/latest.ckpt"
                             " --humans 1 --episodes 2", dir);
  EXPECT_EQ(e.exit_code, 0) << e.err;
  EXPECT_EQ(e.err.find("non-finite"), std::string::npos) << e.err;
  fs::remove_all(dir);
}

// A residual policy trained on tracked perceptions: `eval --checkpoint` runs the tracker for
// the policy and its controller, so on the validation seeds it plays exactly the episodes the
// training env's validation played. The formation error agrees to its 6 printed digits; the
// policy fed raw perceptions instead (its controller still tracked) is 3.5e-5 off here.
// `cemrrl eval --checkpoint` plays a residual policy as training's validation did (same
// seeds, same numbers): its tracker and its controller, set up from the checkpoint's world.
// Leaves the run in dir/run.
void ExpectEvalOfCheckpointMatchesValidation(const fs::path& dir, const std::string& sets) {
  const fs::path run = dir / "run";
  RunResult t = Cemrrl("train --inproc --config " + kSmoke + " --algo mr-sac --episodes 30 "
                       "--checkpoint-every 30 --eval-episodes 0 --set train.validation_episodes=20 "
                       "--set train.warmup_episodes=1 --set scenario.residual_scale=0.5 " +
                       sets + " --out " + run.string(), dir);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const std::vector<std::string> rows = Lines(ReadFile(run / "validation.csv"));
  ASSERT_EQ(rows.size(), 2u);
  const std::vector<std::string> val = Split(rows[1]);  // episode,...,nav_time,afe
  ASSERT_EQ(val.size(), 8u) << rows[1];
  const fs::path ckpt = run / "checkpoints" / "ckpt-30.ckpt";
  const RunResult e = Cemrrl("eval --checkpoint " + ckpt.string() +
                                 " --humans 1 --episodes 20 --seed 1999000000 --out " +
                                 (dir / "eval").string(), dir);
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const std::vector<std::string> eval_rows = Lines(ReadFile(dir / "eval" / "eval.csv"));
  ASSERT_EQ(eval_rows.size(), 2u);
  const std::vector<std::string> ev = Split(eval_rows[1]);
  ASSERT_GE(ev.size(), 12u) << eval_rows[1];
  EXPECT_NEAR(std::stod(ev[3]), std::stod(val[3]), 0.01);   // success
  EXPECT_NEAR(std::stod(ev[11]), std::stod(val[7]), 5e-6);  // AFE
}

TEST(TrainCli, TrackedPolicyEvaluatesAsItsValidation) {
  const fs::path dir = TempDir("train_tracked");
  ExpectEvalOfCheckpointMatchesValidation(dir, "--set scenario.perception_filter=0.2");
  fs::remove_all(dir);
}

// And play the training world's controller, not the paper's.
TEST(TrainCli, ResidualPolicyOnAnotherControllerEvaluatesAsItsValidation) {
  const fs::path dir = TempDir("train_controller");
  ExpectEvalOfCheckpointMatchesValidation(
      dir, "--set scenario.controller_full_avoidance=true "
           "--set scenario.controller_human_margin=0.2");
  fs::remove_all(dir);
}

// Evaluation must track with the training world's prediction too, not the default one.
TEST(TrainCli, TrackedPolicyPredictingByTheMeasuredVelocityEvaluatesAsItsValidation) {
  const fs::path dir = TempDir("train_tracked_measured");
  ExpectEvalOfCheckpointMatchesValidation(
      dir, "--set scenario.perception_filter=0.2 --set scenario.tracker_prediction=measured_velocity");
  fs::remove_all(dir);
}

void ExpectInSolveModeEvaluatesAndIsNotExported(const std::string& mode) {
  const fs::path dir = TempDir("train_" + mode);
  ExpectEvalOfCheckpointMatchesValidation(dir, "--set scenario.residual_mode=" + mode);
  const fs::path ckpt = dir / "run" / "checkpoints" / "ckpt-30.ckpt";
  ASSERT_TRUE(fs::exists(ckpt));
  const RunResult x = Cemrrl("export --checkpoint " + ckpt.string() + " --out " +
                                 (dir / "p.policy").string(), dir);
  EXPECT_EQ(x.exit_code, 2) << x.err;
  EXPECT_EQ(Lines(x.err).size(), 1u) << x.err;
  EXPECT_NE(x.err.find("residual_mode=" + mode), std::string::npos) << x.err;
  EXPECT_FALSE(fs::exists(dir / "p.policy"));
  fs::remove_all(dir);
}

// Residual modes that act inside the controller's solve: eval plays them as training did;
// a policy file cannot carry them, so export refuses in one line.
TEST(TrainCli, ResidualModesInsideTheSolveEvaluateAsTheirValidationAndAreNotExported) {
  for (const std::string mode : {"preferred", "parameters"}) {
    SCOPED_TRACE(mode);
    ExpectInSolveModeEvaluatesAndIsNotExported(mode);
  }
}

// train.validation_episodes: one row per checkpoint, the same numbers `cemrrl eval` gives
// on the same seeds, best.ckpt is the first checkpoint with the highest validation success,
// and a resumed run only replaces it with a better one.
TEST(TrainCli, ValidationRowsMatchEvalAndBestCheckpointIsKept) {
  const fs::path dir = TempDir("train_val");
  const fs::path run = dir / "run";
  const std::string args = "train --inproc --config " + kSmoke +
                           " --checkpoint-every 2 --set train.validation_episodes=30 --out " +
                           run.string();
  RunResult t = Cemrrl(args + " --episodes 6", dir);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  std::vector<std::string> rows = Lines(ReadFile(run / "validation.csv"));
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0], "episode,humans,episodes,success,collision,timeout,nav_time,afe");
  int best_episode = -1;
  double best = -1;
  for (size_t i = 1; i < rows.size(); ++i) {
    const std::vector<std::string> cells = Split(rows[i]);
    ASSERT_EQ(cells.size(), 8u) << rows[i];
    EXPECT_EQ(cells[0], std::to_string(2 * i));
    EXPECT_EQ(cells[1], "1");
    EXPECT_EQ(cells[2], "30");
    const double success = std::stod(cells[3]);
    EXPECT_NEAR(success + std::stod(cells[4]) + std::stod(cells[5]), 100.0, 0.02) << rows[i];
    if (success > best) best = success, best_episode = static_cast<int>(2 * i);
    // eval's scenario h starts at seed + h * 1e6: the validation seeds are 2e9 + k.
    const fs::path ckpt = run / "checkpoints" / ("ckpt-" + cells[0] + ".ckpt");
    const RunResult e = Cemrrl("eval --checkpoint " + ckpt.string() +
                                   " --humans 1 --episodes 30 --seed 1999000000 --out " +
                                   (dir / ("eval" + cells[0])).string(), dir);
    ASSERT_EQ(e.exit_code, 0) << e.err;
    const std::vector<std::string> eval_rows = Lines(ReadFile(dir / ("eval" + cells[0]) / "eval.csv"));
    ASSERT_EQ(eval_rows.size(), 2u);
    const std::vector<std::string> ev = Split(eval_rows[1]);
    // method,humans,episodes,success,success_ci95,collision,collision_ci95,timeout,...
    ASSERT_GE(ev.size(), 8u) << eval_rows[1];
    EXPECT_NEAR(std::stod(ev[3]), success, 0.01) << "episode " << cells[0];
    EXPECT_NEAR(std::stod(ev[5]), std::stod(cells[4]), 0.01) << "episode " << cells[0];
  }
  const fs::path best_ckpt = run / "checkpoints" / "best.ckpt";
  ASSERT_TRUE(fs::exists(best_ckpt));
  EXPECT_EQ(ReadFile(best_ckpt),
            ReadFile(run / "checkpoints" / ("ckpt-" + std::to_string(best_episode) + ".ckpt")));

  // A resumed run whose validation.csv already holds 100% never replaces best.ckpt.
  std::ofstream(run / "validation.csv", std::ios::app) << "6,1,30,100.00,0.00,0.00,1,0.1\n";
  const std::string before = ReadFile(best_ckpt);
  t = Cemrrl(args + " --episodes 10 --resume " + (run / "checkpoints" / "latest.ckpt").string(),
             dir);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_EQ(Lines(ReadFile(run / "validation.csv")).size(), 7u);  // + the 100% row + 8, 10
  EXPECT_EQ(ReadFile(best_ckpt), before);

  // A damaged validation.csv: one line naming the file and the line, exit 2.
  std::ofstream(run / "validation.csv", std::ios::app) << "12,1,30,lots\n";
  t = Cemrrl(args + " --episodes 12 --resume " + (run / "checkpoints" / "latest.ckpt").string(),
             dir);
  EXPECT_EQ(t.exit_code, 2);
  EXPECT_NE(t.err.find((run / "validation.csv").string() + "' line 8"), std::string::npos)
      << t.err;
  EXPECT_EQ(Lines(t.err).size(), 1u) << t.err;
  fs::remove_all(dir);
}

TEST(TrainCli, BadInputsExitTwoWithOneLineNamingTheProblem) {
  const fs::path dir = TempDir("train_bad");
  const fs::path bad = dir / "bad.pbtxt";
  std::ofstream(bad) << "seed: 3\nsac {\n  batchsize: 7\n}\n";
  RunResult r = Cemrrl("train --inproc --config " + bad.string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(bad.string() + ":3:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sac.batchsize"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;

  // Without --inproc `train` is the distributed run: --out is an --inproc flag.
  r = Cemrrl("train --config " + kSmoke + " --out " + (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--inproc"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
  // There --resume is a previous run's folder: a missing one is named, nothing starts.
  r = Cemrrl("train --config " + kSmoke + " --resume " + (dir / "x").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find((dir / "x").string()), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;

  // A negative --keep-checkpoints is refused in both modes (the learners' pruning uses it).
  r = Cemrrl("train --config " + kSmoke + " --keep-checkpoints -1", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--keep-checkpoints -1"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;

  r = Cemrrl("train --inproc --config " + kSmoke + " --algo sac-9000", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("sac-9000"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

TEST(TrainCli, TruncatedOrCorruptCheckpointIsRefused) {
  const fs::path dir = TempDir("ckpt_bad");
  ASSERT_EQ(Cemrrl("train --inproc --config " + kSmoke + " --episodes 2 --out " +
                       (dir / "run").string(), dir).exit_code, 0);
  const std::string good = ReadFile(dir / "run" / "checkpoints" / "latest.ckpt");
  ASSERT_GT(good.size(), 100u);
  const fs::path truncated = dir / "truncated.ckpt", flipped = dir / "flipped.ckpt";
  std::ofstream(truncated, std::ios::binary) << good.substr(0, good.size() - 7);
  std::string corrupt = good;
  corrupt[good.size() / 2] ^= 0x21;
  std::ofstream(flipped, std::ios::binary) << corrupt;
  for (const fs::path& bad : {truncated, flipped}) {
    const RunResult e = Cemrrl("eval --checkpoint " + bad.string() + " --episodes 2", dir);
    EXPECT_EQ(e.exit_code, 2) << bad;
    EXPECT_NE(e.err.find(bad.string()), std::string::npos) << e.err;
    EXPECT_EQ(Lines(e.err).size(), 1u) << e.err;
    EXPECT_EQ(e.out.find("| CEMRRL"), std::string::npos);
    const RunResult t = Cemrrl("train --inproc --resume " + bad.string() + " --episodes 4", dir);
    EXPECT_EQ(t.exit_code, 2) << bad;
  }
  fs::remove_all(dir);
}

// --seeds: one run folder per seed (differing only in the seed), every seed's lines marked
// with it, then one table whose trained rows are the mean over the seeds.
TEST(TrainSeedsCli, OneFolderPerSeedAndOneTableOverThem) {
  const fs::path dir = TempDir("train_seeds");
  const std::string out = (dir / "run").string();
  const RunResult t = Cemrrl("train --inproc --config " + kSmoke +
                                 " --seeds 1,2 --episodes 2 --eval-episodes 2 --out " + out,
                             dir);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const std::string c1 = ReadFile(dir / "run-s1" / "config.pbtxt");
  const std::string c2 = ReadFile(dir / "run-s2" / "config.pbtxt");
  EXPECT_NE(c1.find("\nseed: 1\n"), std::string::npos) << c1.substr(0, 300);
  EXPECT_NE(c2.find("\nseed: 2\n"), std::string::npos) << c2.substr(0, 300);
  EXPECT_EQ(Lines(ReadFile(dir / "run-s2" / "metrics.csv")).size(), 3u);
  EXPECT_NE(t.err.find("[seed 1] "), std::string::npos) << t.err;
  EXPECT_NE(t.err.find("[seed 2] "), std::string::npos) << t.err;
  EXPECT_NE(t.out.find("| CEMRRL, 2 seeds | 1 | 2 |"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("| CEMRRL [seed 2] | 1 | 2 |"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("| ORCA-formation | 1 | 2 |"), std::string::npos) << t.out;
  // The table's CSV: the trained row has seeds = 2 (its last column).
  const std::vector<std::string> rows = Lines(ReadFile(dir / "run-seeds.csv"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(Split(rows[0]).back(), "seeds");
  EXPECT_EQ(Split(rows[1]).front(), "CEMRRL");
  EXPECT_EQ(Split(rows[1]).back(), "2");
  // Each folder also has its own table, as a single run's.
  EXPECT_NE(ReadFile(dir / "run-s1" / "eval.md").find("| CEMRRL | 1 | 2 |"), std::string::npos);
  fs::remove_all(dir);
}

// Side by side: each seed's output goes to its own train.log; a seed that fails does not stop
// the other, and the last line names it with a non-zero exit.
TEST(TrainSeedsCli, ParallelSeedsAndAFailedSeedIsNamed) {
  const fs::path dir = TempDir("seeds_parallel");
  const std::string out = (dir / "run").string();
  // A damaged validation.csv is only found once seed 4's run opens it.
  fs::create_directories(dir / "run-s4");
  std::ofstream(dir / "run-s4" / "validation.csv") << "not,a,validation,file\n1,2\n";
  const RunResult t = Cemrrl("train --inproc --config " + kSmoke +
                                 " --seeds 3,4 --parallel 2 --episodes 2 --checkpoint-every 2"
                                 " --set train.validation_episodes=2 --eval-episodes 0 --out " +
                                 out, dir);
  EXPECT_EQ(t.exit_code, 1) << t.err;
  EXPECT_TRUE(fs::exists(dir / "run-s3" / "checkpoints" / "latest.ckpt"));
  EXPECT_NE(ReadFile(dir / "run-s3" / "train.log").find("ep 2/2"), std::string::npos);
  EXPECT_EQ(t.err.find("[seed 3] "), std::string::npos) << "side by side, logs stay in files";
  const std::vector<std::string> err = Lines(t.err);
  ASSERT_FALSE(err.empty());
  EXPECT_NE(err.back().find("seeds failed: 4"), std::string::npos) << t.err;
  EXPECT_EQ(t.out.find("| CEMRRL"), std::string::npos) << "--eval-episodes 0: no table";
  fs::remove_all(dir);
}

TEST(TrainSeedsCli, BadSeedListsAndConflictsAreRefused) {
  const fs::path dir = TempDir("seeds_bad");
  const std::string train = "train --inproc --config " + kSmoke + " --out " +
                            (dir / "run").string();
  const std::pair<std::string, std::string> cases[] = {
      {" --seeds 1,1", "seed 1 is given twice"},
      {" --seeds 0,2", "--seeds '0'"},
      {" --seeds 1,x", "--seeds 'x'"},
      {" --seeds 1,,2", "--seeds ''"},
      {" --seeds -3", "--seeds '-3'"},
      {" --seeds 1,1000000000", "stay below 1000000000"},
      {" --seeds ''", "empty list"},
      {" --seeds 1,2 --set seed=3", "--set seed"},
      {" --seeds 1,2 --resume " + (dir / "run").string(), "--resume"},
      {" --seeds 1,2 --parallel 0", "--parallel 0"},
      {" --parallel 2", "--parallel needs --seeds"},
  };
  for (const auto& [flags, message] : cases) {
    const RunResult r = Cemrrl(train + flags, dir);
    EXPECT_EQ(r.exit_code, 2) << flags << "\n" << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << flags << "\n" << r.err;
    EXPECT_EQ(Lines(r.err).size(), 1u) << flags << "\n" << r.err;
  }
  // A seed's folder already holding a run: refused before any seed starts.
  fs::create_directories(dir / "run-s2");
  std::ofstream(dir / "run-s2" / "config.pbtxt") << "seed: 2\n";
  const RunResult held = Cemrrl(train + " --seeds 1,2", dir);
  EXPECT_EQ(held.exit_code, 2) << held.err;
  EXPECT_NE(held.err.find("run-s2"), std::string::npos) << held.err;
  EXPECT_FALSE(fs::exists(dir / "run-s1"));
  fs::remove_all(dir);
}

}  // namespace
