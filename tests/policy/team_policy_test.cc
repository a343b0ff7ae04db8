// An exported team policy (cemrrl export) acts exactly as the checkpoint it came from, bit
// for bit, on random and on real observations; eval --policy gives the checkpoint's table;
// a missing, truncated or damaged file is refused in one line.
#include "cemrrl/policy/team_policy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/sim/env.h"
#include "run_cemrrl.h"

namespace cemrrl {
namespace {

namespace fs = std::filesystem;
using testing::Cemrrl;
using testing::RunResult;
using testing::TempDir;

const std::string kSmoke = std::string(CEMRRL_SOURCE_DIR) + "/deploy/configs/smoke.pbtxt";

std::string LatestCkpt(const fs::path& dir) {
  return (dir / "run" / "checkpoints" / "latest.ckpt").string();
}
std::string PolicyFile(const fs::path& dir) { return (dir / "team.policy").string(); }

// Trains the smoke config with `train_args` into dir/run, then exports its newest
// checkpoint to PolicyFile(dir).
void TrainAndExport(const fs::path& dir, const std::string& train_args) {
  const RunResult t = Cemrrl("train --inproc --config " + kSmoke + " " + train_args + " --out " +
                                 (dir / "run").string(), dir);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const RunResult e = Cemrrl("export --checkpoint " + LatestCkpt(dir) + " --out " + PolicyFile(dir), dir);
  ASSERT_EQ(e.exit_code, 0) << e.err;
}

// Loads PolicyFile(dir); a refusal fails the test and returns nothing.
std::optional<policy::TeamPolicy> LoadExported(const fs::path& dir) {
  std::string error;
  std::optional<policy::TeamPolicy> team = policy::TeamPolicy::Load(PolicyFile(dir), &error);
  if (!team) ADD_FAILURE() << error;
  return team;
}

// `bytes` (a policy file) with header field `key` set to `value` is refused, and the error
// names the field and the value.
void ExpectFieldRefused(const fs::path& dir, const std::string& bytes, const std::string& key,
                        const std::string& value) {
  std::string edited = bytes;
  const size_t at = edited.find("\n" + key + "=");
  ASSERT_NE(at, std::string::npos) << key;
  const size_t from = at + key.size() + 2;
  edited.replace(from, edited.find('\n', from) - from, value);
  const std::string bad = (dir / "bad.policy").string();
  std::ofstream(bad, std::ios::binary) << edited;
  std::string error;
  EXPECT_FALSE(policy::TeamPolicy::Load(bad, &error)) << key << "=" << value;
  EXPECT_NE(error.find(key + " '" + value + "'"), std::string::npos) << error;
}

class ExportedPolicy : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(TempDir("export"));
    TrainAndExport(*dir_, "--algo mr-sac --episodes 6");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string Ckpt() { return LatestCkpt(*dir_); }
  static std::string File() { return PolicyFile(*dir_); }
  static fs::path* dir_;
};
fs::path* ExportedPolicy::dir_ = nullptr;

TEST_F(ExportedPolicy, ActsBitForBitAsTheCheckpoint) {
  std::string error;
  std::optional<policy::TeamPolicy> team = policy::TeamPolicy::Load(File(), &error);
  ASSERT_TRUE(team) << error;
  Result<proto::Checkpoint> ck = idl::ReadCheckpoint(Ckpt());
  ASSERT_TRUE(ck.ok()) << ck.status().ToString();
  Result<learner::TrainOptions> o = learner::MakeTrainOptions(ck->config());
  ASSERT_TRUE(o.ok());
  Result<nn::PolicyWeights> w = learner::PolicyWeightsFromCheckpoint(*ck, o->actor);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(team->obs_dim(), o->dims.obs_dim);
  EXPECT_EQ(team->header().at("policy_version"), std::to_string(w->version));
  sim::Env env(o->world, 5);
  Rng rng(6);
  std::vector<float> obs(team->obs_dim());
  int compared = 0;
  for (int r = 0; r < policy::kRobots; ++r) {
    nn::Policy trained(o->actor);
    ASSERT_TRUE(trained.LoadValues(w->robots[r], w->fingerprint).ok());
    for (int k = 0; k < 200; ++k) {
      if (k % 2 == 0) {
        for (float& x : obs) x = static_cast<float>(rng.Uniform(-5.0, 5.0));  // random inputs
      } else {
        if (env.done()) env.Reset();
        env.MlpObs(r, obs);  // what the simulator shows the robot
        env.Step({});
      }
      std::array<float, 2> want{};
      float lp = 0;
      trained.Act(obs, nullptr, /*deterministic=*/true, want, &lp);
      const std::array<float, 2> got = team->Act(r, obs);
      ASSERT_EQ(std::memcmp(got.data(), want.data(), sizeof(got)), 0)
          << "robot " << r << " input " << k << ": " << got[0] << "," << got[1] << " vs " << want[0]
          << "," << want[1];
      ++compared;
    }
  }
  EXPECT_EQ(compared, 600);
}

TEST_F(ExportedPolicy, EvalOfTheFileGivesTheCheckpointsTable) {
  const RunResult e = Cemrrl("eval --checkpoint " + Ckpt() + " --policy " + File() +
                                 " --humans 2 --episodes 20", *dir_);
  ASSERT_EQ(e.exit_code, 0) << e.err;
  // Rows: "| MR-SAC | 2 | 20 | ... |" and "| MR-SAC (exported) | 2 | 20 | ... |".
  const size_t a = e.out.find("| MR-SAC | 2 | 20 |");
  const size_t b = e.out.find("| MR-SAC (exported) | 2 | 20 |");
  ASSERT_NE(a, std::string::npos) << e.out;
  ASSERT_NE(b, std::string::npos) << e.out;
  const std::string row_a = e.out.substr(a + std::strlen("| MR-SAC |"), e.out.find('\n', a) - a - 10);
  const std::string row_b = e.out.substr(b + std::strlen("| MR-SAC (exported) |"),
                                         e.out.find('\n', b) - b - 21);
  EXPECT_EQ(row_a, row_b);
}

TEST_F(ExportedPolicy, BadFilesAreRefusedInOneLine) {
  std::string error;
  EXPECT_FALSE(policy::TeamPolicy::Load((*dir_ / "missing.policy").string(), &error));
  EXPECT_NE(error.find("missing.policy"), std::string::npos) << error;
  // A folder opens as a stream and its read throws: that used to abort `eval --policy`.
  std::filesystem::create_directories(*dir_ / "folder.policy");
  EXPECT_FALSE(policy::TeamPolicy::Load((*dir_ / "folder.policy").string(), &error));
  EXPECT_NE(error.find("folder.policy': is a directory"), std::string::npos) << error;
  // Writing onto that folder fails at the rename and leaves no temporary behind.
  std::optional<policy::TeamPolicy> good = policy::TeamPolicy::Load(File(), &error);
  ASSERT_TRUE(good.has_value()) << error;
  EXPECT_FALSE(good->Write((*dir_ / "folder.policy").string(), &error));
  EXPECT_NE(error.find("rename"), std::string::npos) << error;
  EXPECT_FALSE(std::filesystem::exists(*dir_ / "folder.policy.tmp"));
  const std::string bytes = testing::ReadFile(File());
  auto write = [&](const std::string& name, const std::string& content) {
    const std::string p = (*dir_ / name).string();
    std::ofstream(p, std::ios::binary) << content;
    return p;
  };
  const std::string truncated = write("truncated.policy", bytes.substr(0, bytes.size() - 100));
  EXPECT_FALSE(policy::TeamPolicy::Load(truncated, &error));
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x10;
  EXPECT_FALSE(policy::TeamPolicy::Load(write("flipped.policy", flipped), &error));
  EXPECT_NE(error.find("checksum"), std::string::npos) << error;
  std::string newer = bytes;
  const size_t at = newer.find("format_version=1");
  ASSERT_NE(at, std::string::npos);
  newer[at + std::strlen("format_version=")] = '9';
  EXPECT_FALSE(policy::TeamPolicy::Load(write("newer.policy", newer), &error));
  EXPECT_NE(error.find("format_version"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
  // The CLI: exit 2 and the file named.
  const RunResult e = Cemrrl("eval --policy " + truncated + " --humans 1 --episodes 1", *dir_);
  EXPECT_EQ(e.exit_code, 2);
  EXPECT_NE(e.err.find("truncated.policy"), std::string::npos) << e.err;
}

// `eval` of a residual MR-SAC checkpoint and of its exported file gives the same row.
void ExpectCheckpointAndFilePlayAlike(const fs::path& dir, const std::string& ckpt,
                                      const std::string& file) {
  const RunResult both = Cemrrl("eval --checkpoint " + ckpt + " --policy " + file +
                                    " --humans 3 --episodes 20", dir);
  ASSERT_EQ(both.exit_code, 0) << both.err;
  const size_t at_ckpt = both.out.find("| MR-SAC (residual) | 3 | 20 |");
  const size_t at_file = both.out.find("| MR-SAC (residual) (exported) | 3 | 20 |");
  ASSERT_NE(at_ckpt, std::string::npos) << both.out;
  ASSERT_NE(at_file, std::string::npos) << both.out;
  const auto row_rest = [&](size_t at) {
    const size_t start = both.out.find("| 3 | 20 |", at);
    return both.out.substr(start, both.out.find('\n', start) - start);
  };
  EXPECT_EQ(row_rest(at_ckpt), row_rest(at_file));
}

// A policy trained on tracked perceptions (scenario perception_filter, tracker_prediction,
// tracker_self_along_heading) carries the tracker's gain, prediction and projection;
// evaluated from its file or its checkpoint, it and its controller read the same estimates
// and play the same episodes; a gain out of range or a rule the reader does not know is
// refused.
TEST(ExportedTrackedPolicy, CarriesItsTrackerAndEvaluatesAsItsCheckpoint) {
  const fs::path dir = TempDir("export-tracked");
  ASSERT_NO_FATAL_FAILURE(TrainAndExport(dir, "--algo mr-sac --episodes 6 --set "
                                              "scenario.residual_scale=0.5 --set "
                                              "scenario.perception_filter=0.2 --set "
                                              "scenario.tracker_prediction=measured_velocity "
                                              "--set scenario.tracker_self_along_heading=true"));
  const std::string ckpt = LatestCkpt(dir);
  const std::string file = PolicyFile(dir);
  const std::optional<policy::TeamPolicy> team = LoadExported(dir);
  ASSERT_TRUE(team);
  EXPECT_EQ(team->perception_filter(), 0.2);
  EXPECT_EQ(team->residual_filter(), 1.0);
  EXPECT_EQ(team->tracker_prediction(), "measured_velocity");
  EXPECT_TRUE(team->tracker_self_along_heading());
  ASSERT_NO_FATAL_FAILURE(ExpectCheckpointAndFilePlayAlike(dir, ckpt, file));
  // Written by the library with the default prediction, it loads as that...
  std::map<std::string, std::string> header = team->header();
  header["tracker_prediction"] = "last_velocity";
  const policy::TeamPolicy last({team->layers(0), team->layers(1), team->layers(2)}, header,
                                std::nullopt);
  const std::string last_file = (dir / "last.policy").string();
  std::string error;
  ASSERT_TRUE(last.Write(last_file, &error)) << error;
  std::optional<policy::TeamPolicy> reloaded = policy::TeamPolicy::Load(last_file, &error);
  ASSERT_TRUE(reloaded) << error;
  EXPECT_EQ(reloaded->tracker_prediction(), "last_velocity");
  // ...and a prediction this reader does not know, or a gain out of range, is refused.
  const std::string bytes = testing::ReadFile(file);
  ExpectFieldRefused(dir, bytes, "tracker_prediction", "next_velocity");
  ExpectFieldRefused(dir, bytes, "tracker_self_along_heading", "yes");
  ExpectFieldRefused(dir, bytes, "perception_filter", "7.2");
  fs::remove_all(dir);
}

// A residual policy trained on another controller than the paper's (scenario
// controller_full_avoidance, controller_human_margin) carries it: from its file it plays as
// its checkpoint, and a damaged field is refused, naming it.
TEST(ExportedResidualPolicy, CarriesItsControllerAndEvaluatesAsItsCheckpoint) {
  const fs::path dir = TempDir("export-controller");
  ASSERT_NO_FATAL_FAILURE(TrainAndExport(dir, "--algo mr-sac --episodes 6 --set "
                                              "scenario.residual_scale=0.5 --set "
                                              "scenario.controller_full_avoidance=true --set "
                                              "scenario.controller_human_margin=0.2"));
  const std::string file = PolicyFile(dir);
  const std::optional<policy::TeamPolicy> team = LoadExported(dir);
  ASSERT_TRUE(team);
  EXPECT_TRUE(team->controller_full_avoidance());
  EXPECT_EQ(team->controller_human_margin(), 0.2);
  ASSERT_NO_FATAL_FAILURE(ExpectCheckpointAndFilePlayAlike(dir, LatestCkpt(dir), file));
  const std::string bytes = testing::ReadFile(file);
  ExpectFieldRefused(dir, bytes, "controller_full_avoidance", "maybe");
  ExpectFieldRefused(dir, bytes, "controller_human_margin", "7.2");
  fs::remove_all(dir);
}

// A residual policy (scenario residual_scale) exports as format 2 with its scale, its
// corrections land on the controller as the checkpoint's do, and a file whose version and
// scale disagree is refused.
TEST(ExportedResidualPolicy, CarriesItsScaleAndEvaluatesAsItsCheckpoint) {
  const fs::path dir = TempDir("export-residual");
  ASSERT_NO_FATAL_FAILURE(
      TrainAndExport(dir, "--algo mr-sac --episodes 6 --set scenario.residual_scale=0.5"));
  const std::string ckpt = LatestCkpt(dir);
  const std::string file = PolicyFile(dir);
  std::string error;
  std::optional<policy::TeamPolicy> team = policy::TeamPolicy::Load(file, &error);
  ASSERT_TRUE(team) << error;
  EXPECT_EQ(team->header().at("format_version"), std::to_string(policy::kResidualFormatVersion));
  EXPECT_EQ(team->residual_scale(), 0.5);
  std::vector<float> obs(team->obs_dim(), 0.25f);
  const std::array<float, 2> r = team->Act(1, obs);
  const std::array<float, 2> a = team->ActOnController(1, obs, {0.9f, -0.2f});
  EXPECT_FLOAT_EQ(a[0], std::clamp(0.9f + 0.5f * r[0], -1.0f, 1.0f));
  EXPECT_FLOAT_EQ(a[1], std::clamp(-0.2f + 0.5f * r[1], -1.0f, 1.0f));

  // Named apart from a plain MR-SAC, so a table over seeds never averages the two.
  ASSERT_NO_FATAL_FAILURE(ExpectCheckpointAndFilePlayAlike(dir, ckpt, file));

  std::string bytes = testing::ReadFile(file);
  const size_t v = bytes.find("format_version=2");
  ASSERT_NE(v, std::string::npos);
  bytes[v + std::strlen("format_version=")] = '1';  // an old reader's view of it
  const std::string downgraded = (dir / "downgraded.policy").string();
  std::ofstream(downgraded, std::ios::binary) << bytes;
  EXPECT_FALSE(policy::TeamPolicy::Load(downgraded, &error));
  EXPECT_NE(error.find("residual_scale"), std::string::npos) << error;
  EXPECT_EQ(team->residual_filter(), 1.0);  // trained without the filter
  ExpectFieldRefused(dir, testing::ReadFile(file), "residual_filter", "7");
  // A residual test world would put a second controller under every method.
  const RunResult world = Cemrrl("eval --baseline --checkpoint " + ckpt + " --scenario "
                                 "'circle_crossing(residual_scale=0.5)' --humans 3 --episodes 2", dir);
  EXPECT_EQ(world.exit_code, 2);
  EXPECT_NE(world.err.find("residual_scale"), std::string::npos) << world.err;
  fs::remove_all(dir);
}

// An attention (-Att) policy exports as format 3 with its encoders, acts as its checkpoint
// to float round-off (the library's encoder is a plain re-implementation of the training
// kernels) at any number of observation rows, evaluates, and refuses a downgraded header.
TEST(ExportedAttentionPolicy, ActsAsItsCheckpointAtAnyCrowdSize) {
  const fs::path dir = TempDir("export-attention");
  ASSERT_NO_FATAL_FAILURE(
      TrainAndExport(dir, "--algo mr-sac-att --episodes 4 --set scenario.residual_scale=0.5"));
  const std::string ckpt = LatestCkpt(dir);
  const std::string file = PolicyFile(dir);
  std::string error;
  std::optional<policy::TeamPolicy> team = policy::TeamPolicy::Load(file, &error);
  ASSERT_TRUE(team) << error;
  ASSERT_TRUE(team->attention());
  EXPECT_EQ(team->header().at("format_version"), std::to_string(policy::kAttentionFormatVersion));
  EXPECT_EQ(team->residual_scale(), 0.5);
  EXPECT_EQ(team->self_dim(), sim::kSelfDim);
  EXPECT_EQ(team->row_dim(), sim::kRowDim);
  EXPECT_FALSE(team->Reads(sim::kSelfDim + sim::kRowDim / 2));
  EXPECT_FALSE(team->Reads(sim::kSelfDim));

  Result<proto::Checkpoint> ck = idl::ReadCheckpoint(ckpt);
  ASSERT_TRUE(ck.ok()) << ck.status().ToString();
  Result<learner::TrainOptions> o = learner::MakeTrainOptions(ck->config());
  ASSERT_TRUE(o.ok());
  ASSERT_TRUE(o->attention);
  Rng rng(7);
  double largest_gap = 0.0, largest_action = 0.0;
  for (int humans : {1, 4, 9}) {  // rows = 2 robots + humans: crowds training never saw
    nn::ActorConfig config = o->actor;
    config.encoder.rows = 2 + humans;
    config.encoder.obs_dim = sim::kSelfDim + config.encoder.rows * sim::kRowDim;
    Result<nn::PolicyWeights> w = learner::PolicyWeightsFromCheckpoint(*ck, config);
    ASSERT_TRUE(w.ok()) << w.status().ToString();
    sim::WorldModel world = o->world;
    world.num_humans = humans;
    sim::Env env(world, 5);
    std::vector<float> obs(config.encoder.obs_dim);
    ASSERT_TRUE(team->Reads(obs.size()));
    for (int r = 0; r < policy::kRobots; ++r) {
      nn::Policy trained(config);
      ASSERT_TRUE(trained.LoadValues(w->robots[r], w->fingerprint).ok());
      for (int k = 0; k < 60; ++k) {
        if (k % 2 == 0) {
          for (float& x : obs) x = static_cast<float>(rng.Uniform(-5.0, 5.0));
        } else {
          if (env.done()) env.Reset();
          env.AttentionObs(r, obs);
          env.Step({});
        }
        std::array<float, 2> want{};
        float lp = 0;
        trained.Act(obs, nullptr, /*deterministic=*/true, want, &lp);
        const std::array<float, 2> got = team->Act(r, obs);
        for (int a = 0; a < 2; ++a) {
          largest_gap = std::max(largest_gap, static_cast<double>(std::abs(got[a] - want[a])));
          largest_action = std::max(largest_action, static_cast<double>(std::abs(want[a])));
        }
      }
    }
  }
  // A residual policy starts with small corrections, so the bound is relative: round-off
  // is ~1e-7 of the actions, an encoder without the 1/sqrt(d_h) score scale ~3e-2.
  EXPECT_GT(largest_action, 1e-3);  // the comparison saw actions that are not all zero
  EXPECT_LE(largest_gap, 1e-4 * largest_action) << "largest action " << largest_action;

  const RunResult both = Cemrrl("eval --checkpoint " + ckpt + " --policy " + file +
                                    " --humans 3 --episodes 10", dir);
  ASSERT_EQ(both.exit_code, 0) << both.err;
  EXPECT_NE(both.out.find("| MR-SAC-Att (residual) (exported) | 3 | 10 |"), std::string::npos)
      << both.out;

  const RunResult drive = testing::Run(CEMRRL_DRIVE_TEAM,
                                       file + " 'circle_crossing(humans=6)' 2", dir);
  EXPECT_EQ(drive.exit_code, 0) << drive.err;
  EXPECT_NE(drive.out.find("of 2 episodes reached the goal"), std::string::npos) << drive.out;

  std::string bytes = testing::ReadFile(file);
  const size_t v = bytes.find("format_version=3");
  ASSERT_NE(v, std::string::npos);
  bytes[v + std::strlen("format_version=")] = '2';  // a residual MLP reader's view of it
  const std::string downgraded = (dir / "downgraded.policy").string();
  std::ofstream(downgraded, std::ios::binary) << bytes;
  EXPECT_FALSE(policy::TeamPolicy::Load(downgraded, &error));
  EXPECT_NE(error.find("encoder"), std::string::npos) << error;
  fs::remove_all(dir);
}

// The library's example, run on the shipped residual policy: it must put the corrections on
// the controller (driving with them as commands reached the goal in 0 of 50 episodes; the
// shipped file reaches it in about 80 %).
TEST(DriveTeamExample, DrivesTheShippedResidualPolicyToTheGoal) {
  const fs::path dir = TempDir("drive-team");
  const std::string shipped =
      std::string(CEMRRL_SOURCE_DIR) + "/tests/fixtures/policies/mr-sac-residual.policy";
  const RunResult r = testing::Run(CEMRRL_DRIVE_TEAM, shipped + " 'circle_crossing(humans=5)' 20", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int reached = -1, episodes = 0;
  const size_t at = r.out.find(" of 20 episodes reached the goal");
  ASSERT_NE(at, std::string::npos) << r.out;
  const size_t line = r.out.rfind('\n', at);
  ASSERT_EQ(std::sscanf(r.out.c_str() + (line == std::string::npos ? 0 : line + 1), "%d of %d",
                        &reached, &episodes), 2);
  EXPECT_GE(reached, 10) << r.out;
  fs::remove_all(dir);
}

}  // namespace
TEST(DriveTeam, HelpShowsAnExampleAndBadNumbersAreOneLineErrors) {
  const fs::path dir = TempDir("drive-team-args");
  const RunResult help = testing::Run(CEMRRL_DRIVE_TEAM, "--help", dir);
  EXPECT_EQ(help.exit_code, 0) << help.err;
  EXPECT_NE(help.out.find("example: cemrrl-drive-team "), std::string::npos) << help.out;
  const std::string shipped =
      std::string(CEMRRL_SOURCE_DIR) + "/tests/fixtures/policies/mr-sac-residual.policy";
  for (const char* bad : {"abc", "0", "-3", "2x"}) {
    const RunResult r = testing::Run(
        CEMRRL_DRIVE_TEAM, shipped + " 'circle_crossing(humans=5)' " + bad, dir);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_EQ(r.err, std::string("error: episodes '") + bad +
                         "': must be a whole number in [1, 1000000]\n") << bad;
  }
  const RunResult seed = testing::Run(CEMRRL_DRIVE_TEAM, shipped + " 'circle_crossing(humans=5)' 1 x", dir);
  EXPECT_EQ(seed.exit_code, 2);
  EXPECT_EQ(seed.err, "error: seed 'x': must be a whole number >= 0\n");
  fs::remove_all(dir);
}

}  // namespace cemrrl
