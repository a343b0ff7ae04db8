// Exact resume past warm-up (a checkpoint save, load and identical continuation):
// train N episodes == train K, checkpoint (replays + warm-up progress included), restore into
// a fresh trainer, train N-K, bit for bit in returns, r_int, losses and temperatures; and a
// checkpoint written without replays still restores, re-warming.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/run/inproc.h"
#include "tiny_trainer.h"

namespace cemrrl::learner {
namespace {

proto::RunConfig Config(const std::string& algorithm, bool replay) {
  return TinyConfig({.seed = 5, .humans = 2, .algorithm = algorithm,
                     .train = std::string("warmup_episodes: 2 checkpoint_replay: ") +
                              (replay ? "true" : "false"),
                     .sac_capacity = 60,  // wraps: eviction
                     .intrinsic_capacity = 50},
                    "resume_test");
}

std::unique_ptr<run::InProcessTrainer> Make(const proto::RunConfig& config) {
  return MakeTrainer(config);
}


TEST(InprocResume, CheckpointAfterUpdatesContinuesBitForBit) {
  for (const char* algorithm : {"CEMRRL", "MR_SAC", "MR_ATT_RL"}) {
    SCOPED_TRACE(algorithm);
    const proto::RunConfig c = Config(algorithm, true);
    std::unique_ptr<run::InProcessTrainer> whole = Make(c);
    const std::vector<EpisodeReport> ref = Play(*whole, 8);

    std::unique_ptr<run::InProcessTrainer> first = Make(c);
    const std::vector<EpisodeReport> head = Play(*first, 5);
    for (int k = 0; k < 5; ++k) ExpectSameEpisode(head[k], ref[k]);  // determinism baseline
    ASSERT_GT(first->ac().updates(), 0);  // updates happened before the capture
    ASSERT_GT(first->ac().replay().total_inserted(), first->ac().replay().capacity());
    const proto::Checkpoint saved = CaptureCheckpoint(ViewsOf(*first), c);
    first.reset();  // nothing survives but the checkpoint

    std::unique_ptr<run::InProcessTrainer> resumed = Make(c);
    ASSERT_TRUE(RestoreCheckpoint(saved, ViewsOf(*resumed)).ok());
    ASSERT_TRUE(resumed->AfterRestore().ok());
    const std::vector<EpisodeReport> tail = Play(*resumed, 3);
    ASSERT_EQ(tail.size(), 3u);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(tail[k].ac.updates, 0);
      ExpectSameEpisode(tail[k], ref[5 + k]);
    }
    EXPECT_EQ(resumed->ac().updates(), whole->ac().updates());
  }
}

TEST(InprocResume, CheckpointWithoutReplayRestoresAndReWarms) {
  const proto::RunConfig c = Config("CEMRRL", false);
  std::unique_ptr<run::InProcessTrainer> a = Make(c);
  Play(*a, 3);
  ASSERT_GT(a->ac().updates(), 0);
  const proto::Checkpoint saved = CaptureCheckpoint(ViewsOf(*a), c);
  EXPECT_EQ(saved.replays_size(), 0);
  const proto::Checkpoint with_replay = CaptureCheckpoint(ViewsOf(*a), Config("CEMRRL", true));
  ASSERT_EQ(with_replay.replays_size(), 2);
  EXPECT_GT(with_replay.ByteSizeLong(), saved.ByteSizeLong());

  std::unique_ptr<run::InProcessTrainer> b = Make(c);
  ASSERT_TRUE(RestoreCheckpoint(saved, ViewsOf(*b)).ok());
  ASSERT_TRUE(b->AfterRestore().ok());
  EXPECT_EQ(b->ac().updates(), a->ac().updates());
  EXPECT_EQ(b->ac().warmup_progress(), 0);
  EXPECT_EQ(b->ac().replay().size(), 0u);
  // The first episode after the restore is warm-up again (no updates); the original learns.
  const EpisodeReport ra = Play(*a, 1).at(0), rb = Play(*b, 1).at(0);
  EXPECT_GT(ra.ac.updates, 0);
  EXPECT_EQ(rb.ac.updates, 0);
  EXPECT_EQ(rb.ac_updates, ra.ac_updates - ra.ac.updates);
}

TEST(InprocResume, CorruptOrMissingReplaySnapshotIsRefusedBeforeAnythingIsWritten) {
  const proto::RunConfig c = Config("CEMRRL", true);
  std::unique_ptr<run::InProcessTrainer> a = Make(c);
  Play(*a, 3);
  const proto::Checkpoint saved = CaptureCheckpoint(ViewsOf(*a), c);
  proto::Checkpoint truncated = saved;
  for (proto::ReplaySnapshot& r : *truncated.mutable_replays()) {
    if (r.name() == "intrinsic") r.mutable_data()->resize(r.data().size() / 2);
  }
  std::unique_ptr<run::InProcessTrainer> b = Make(c);
  const std::string before = CaptureCheckpoint(ViewsOf(*b), c).networks(0).SerializeAsString();
  const Status s = RestoreCheckpoint(truncated, ViewsOf(*b));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), ErrorCode::kDataLoss);
  EXPECT_NE(s.message().find("replay 'intrinsic'"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("truncated"), std::string::npos) << s.message();
  EXPECT_EQ(CaptureCheckpoint(ViewsOf(*b), c).networks(0).SerializeAsString(), before);
  EXPECT_EQ(b->ac().replay().size(), 0u);

  proto::Checkpoint missing = saved;
  missing.mutable_replays()->RemoveLast();
  const Status m = RestoreCheckpoint(missing, ViewsOf(*b));
  EXPECT_EQ(m.code(), ErrorCode::kFailedPrecondition);
  EXPECT_NE(m.message().find("has no replay"), std::string::npos) << m.message();
}

}  // namespace
}  // namespace cemrrl::learner
