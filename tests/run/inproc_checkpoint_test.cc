// Checkpoints of the in-process trainer (learner/checkpointing.h): a restored trainer holds
// exactly the saved state and plays the continuation the original plays; corrupt or
// mismatched checkpoints are refused.
#include "cemrrl/learner/checkpointing.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/idl/config.h"
#include "cemrrl/run/inproc.h"
#include "tiny_trainer.h"

namespace cemrrl::learner {
namespace {

proto::RunConfig Config(const std::string& algorithm, int warmup) {
  return TinyConfig({.seed = 11, .humans = 2, .algorithm = algorithm,
                     .train = "warmup_episodes: " + std::to_string(warmup)},
                    "checkpoint_test");
}

std::unique_ptr<run::InProcessTrainer> Make(const proto::RunConfig& config) {
  return MakeTrainer(config);
}

// The state part of a checkpoint (the creation time differs between captures).
std::string StateBytes(proto::Checkpoint ck) {
  ck.clear_created_unix_ms();
  return ck.SerializeAsString();
}

std::unique_ptr<run::InProcessTrainer> Restored(const proto::RunConfig& c, const proto::Checkpoint& ck) {
  std::unique_ptr<run::InProcessTrainer> t = Make(c);
  const Status s = RestoreCheckpoint(ck, ViewsOf(*t));
  EXPECT_TRUE(s.ok()) << s.ToString();
  EXPECT_TRUE(t->AfterRestore().ok());
  return t;
}

TEST(InprocCheckpoint, RestoreReproducesTheWholeStateAfterLearning) {
  for (const char* algorithm : {"CEMRRL", "MR_SAC", "CEMRRL_ATT"}) {
    SCOPED_TRACE(algorithm);
    const proto::RunConfig c = Config(algorithm, 1);
    std::unique_ptr<run::InProcessTrainer> a = Make(c);
    Play(*a, 4);  // 3 episodes past warm-up: networks, Adam moments, temperatures moved
    ASSERT_GT(a->ac().updates(), 0);
    const proto::Checkpoint saved = CaptureCheckpoint(ViewsOf(*a), c);
    std::unique_ptr<run::InProcessTrainer> fresh = Make(c);
    EXPECT_NE(StateBytes(CaptureCheckpoint(ViewsOf(*fresh), c)), StateBytes(saved));
    std::unique_ptr<run::InProcessTrainer> b = Restored(c, saved);
    EXPECT_EQ(StateBytes(CaptureCheckpoint(ViewsOf(*b), c)), StateBytes(saved));
    EXPECT_EQ(b->counters().episodes, 4);
    // The next episode is played with the restored weights, RNG streams and replays: the
    // same trajectory, r_int and updates (inproc_resume_test checks losses over episodes).
    const EpisodeReport ra = Play(*a, 1).at(0), rb = Play(*b, 1).at(0);
    ExpectSameEpisode(ra, rb);
  }
}

TEST(InprocCheckpoint, ContinuationIsIdenticalWhileNeitherLearns) {
  // Warm-up longer than the run: the only state is RNGs, counters and initial weights, so
  // the continuation (r_int included) must match bit for bit for several episodes.
  const proto::RunConfig c = Config("CEMRRL", 100);
  std::unique_ptr<run::InProcessTrainer> a = Make(c);
  Play(*a, 3);
  const proto::Checkpoint saved = CaptureCheckpoint(ViewsOf(*a), c);
  std::unique_ptr<run::InProcessTrainer> b = Restored(c, saved);
  const std::vector<EpisodeReport> ra = Play(*a, 3), rb = Play(*b, 3);
  ASSERT_EQ(ra.size(), 3u);
  ASSERT_EQ(rb.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(ra[k].episode, rb[k].episode);
    EXPECT_EQ(ra[k].steps, rb[k].steps);
    EXPECT_EQ(ra[k].ext_return_sum, rb[k].ext_return_sum);
    EXPECT_EQ(ra[k].mean_r_int, rb[k].mean_r_int);
  }
  // And a fresh trainer (not restored) plays something else: the RNG state mattered.
  std::unique_ptr<run::InProcessTrainer> fresh = Make(c);
  EXPECT_NE(Play(*fresh, 1).at(0).ext_return_sum, ra[0].ext_return_sum);
}

TEST(InprocCheckpoint, FileRoundTripAndCorruptFilesAreRefused) {
  const proto::RunConfig c = Config("CEMRRL", 1);
  std::unique_ptr<run::InProcessTrainer> a = Make(c);
  Play(*a, 2);
  const proto::Checkpoint saved = CaptureCheckpoint(ViewsOf(*a), c);
  const std::string dir = std::filesystem::temp_directory_path() /
                          ("cemrrl_ckpt_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/a.ckpt";
  ASSERT_TRUE(idl::WriteCheckpointAtomic(path, saved).ok());
  Result<proto::Checkpoint> back = idl::ReadCheckpoint(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(StateBytes(*back), StateBytes(saved));

  std::string bytes;
  {
    std::ifstream f(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), {});
  }
  const std::string truncated = dir + "/t.ckpt", flipped = dir + "/f.ckpt";
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  std::string corrupt = bytes;
  corrupt[corrupt.size() - 10] ^= 0x5a;
  std::ofstream(flipped, std::ios::binary) << corrupt;
  for (const std::string& bad : {truncated, flipped}) {
    Result<proto::Checkpoint> r = idl::ReadCheckpoint(bad);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), ErrorCode::kDataLoss);
    EXPECT_NE(r.status().message().find(bad), std::string::npos) << r.status().message();
  }
  std::filesystem::remove_all(dir);
}

TEST(InprocCheckpoint, ArchitectureMismatchIsRefusedWithoutTouchingTheTrainer) {
  proto::RunConfig c = Config("CEMRRL", 1);
  std::unique_ptr<run::InProcessTrainer> a = Make(c);
  const proto::Checkpoint saved = CaptureCheckpoint(ViewsOf(*a), c);
  proto::RunConfig wider = c;
  ASSERT_TRUE(idl::ApplyOverride(&wider, "networks.actor_hidden=24").ok());
  std::unique_ptr<run::InProcessTrainer> b = Make(wider);
  const std::string before = StateBytes(CaptureCheckpoint(ViewsOf(*b), wider));
  const Status s = RestoreCheckpoint(saved, ViewsOf(*b));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), ErrorCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("robot0.actor"), std::string::npos) << s.message();
  EXPECT_EQ(StateBytes(CaptureCheckpoint(ViewsOf(*b), wider)), before);

  proto::Checkpoint no_rng = saved;
  no_rng.clear_rngs();
  std::unique_ptr<run::InProcessTrainer> d = Make(c);
  EXPECT_EQ(RestoreCheckpoint(no_rng, ViewsOf(*d)).code(), ErrorCode::kFailedPrecondition);
  EXPECT_FALSE(PolicyWeightsFromCheckpoint(saved, b->options().actor).ok());
  Result<nn::PolicyWeights> w = PolicyWeightsFromCheckpoint(saved, a->options().actor);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_EQ(w->robots[0].size(), a->ac().Weights().robots[0].size());
}

}  // namespace
}  // namespace cemrrl::learner
