// Checkpoints of the distributed learner processes (learner/learner_checkpoint.h): each
// role's part round-trips exactly into fresh learners, a part is refused by the other role,
// two parts merge into a "both" checkpoint, and the periodic schedule writes atomically.
#include "cemrrl/learner/learner_checkpoint.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>
#include <thread>

#include "cemrrl/idl/checkpoint.h"
#include "tiny_trainer.h"

namespace cemrrl::learner {
namespace {

namespace fs = std::filesystem;

proto::RunConfig Config() {
  return TinyConfig({.seed = 5, .humans = 1, .algorithm = "CEMRRL", .train = "warmup_episodes: 1"},
                    "role_checkpoint_test");
}

std::string StateBytes(proto::Checkpoint ck) {
  ck.clear_created_unix_ms();
  return ck.SerializeAsString();
}

// A trainer that learned for a few episodes: both learners' nets, Adam, replays moved.
std::unique_ptr<run::InProcessTrainer> Trained(const proto::RunConfig& c) {
  std::unique_ptr<run::InProcessTrainer> t = MakeTrainer(c);
  Play(*t, 3);
  EXPECT_GT(t->ac().updates(), 0);
  EXPECT_GT(t->intrinsic().counters().updates, 0);
  return t;
}

fs::path Dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("cemrrl_role_ckpt_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

TEST(RoleCheckpoint, EachRolePartRoundTripsIntoFreshLearners) {
  const proto::RunConfig c = Config();
  std::unique_ptr<run::InProcessTrainer> a = Trained(c);
  // What a distributed actor-critic learner holds per stream, for refusing resends.
  a->ac().mutable_stream_marks()[{1, 0}] = {0x1234'5678'9abc'def0ull, 41};
  a->ac().mutable_stream_marks()[{0, 2}] = {7, 3};
  const proto::Checkpoint in_part = CaptureLearnerCheckpoint(nullptr, &a->intrinsic(), c);
  const proto::Checkpoint ac_part = CaptureLearnerCheckpoint(&a->ac(), nullptr, c);
  EXPECT_EQ(ac_part.ingested_streams_size(), 2);
  EXPECT_EQ(in_part.ingested_streams_size(), 0);
  EXPECT_EQ(in_part.role(), "intrinsic");
  EXPECT_EQ(ac_part.role(), "actor_critic");
  EXPECT_TRUE(HasIntrinsicPart(in_part) && !HasActorCriticPart(in_part));
  EXPECT_TRUE(HasActorCriticPart(ac_part) && !HasIntrinsicPart(ac_part));
  EXPECT_EQ(ac_part.counters().policy_version(), a->ac().updates());
  EXPECT_EQ(CheckpointCounter(in_part, "intrinsic_updates"), a->intrinsic().counters().updates);
  EXPECT_EQ(CheckpointCounter(ac_part, "intrinsic_updates"), -1) << "no other part's counters";

  std::unique_ptr<run::InProcessTrainer> b = MakeTrainer(c);
  ASSERT_NE(StateBytes(CaptureLearnerCheckpoint(nullptr, &b->intrinsic(), c)), StateBytes(in_part));
  ASSERT_NE(StateBytes(CaptureLearnerCheckpoint(&b->ac(), nullptr, c)), StateBytes(ac_part));
  ASSERT_TRUE(RestoreLearnerCheckpoint(in_part, nullptr, &b->intrinsic()).ok());
  ASSERT_TRUE(RestoreLearnerCheckpoint(ac_part, &b->ac(), nullptr).ok());
  // Parameters, Adam moments, counters, RNGs and replays: identical.
  EXPECT_EQ(StateBytes(CaptureLearnerCheckpoint(nullptr, &b->intrinsic(), c)), StateBytes(in_part));
  EXPECT_EQ(StateBytes(CaptureLearnerCheckpoint(&b->ac(), nullptr, c)), StateBytes(ac_part));
  EXPECT_EQ(b->ac().updates(), a->ac().updates()) << "the policy version continues";
  EXPECT_EQ(b->ac().Weights().version, a->ac().updates());
  EXPECT_EQ(b->ac().Weights().robots[0], a->ac().Weights().robots[0]);
  EXPECT_EQ(b->intrinsic().beta(), a->intrinsic().beta());
  EXPECT_EQ(b->ac().replay().size(), a->ac().replay().size());
  ASSERT_EQ(b->ac().stream_marks().size(), 2u);
  EXPECT_EQ(b->ac().stream_marks().at({1, 0}).actor_instance, 0x1234'5678'9abc'def0ull);
  EXPECT_EQ(b->ac().stream_marks().at({1, 0}).episode, 41u);
  EXPECT_EQ(b->ac().stream_marks().at({0, 2}).episode, 3u);
  // Merged into the file of a "both" learner, the marks stay.
  proto::Checkpoint both = ac_part;
  MergeCheckpointPart(in_part, &both);
  EXPECT_EQ(both.ingested_streams_size(), 2);
}

// What a restored learner does, not only what it holds: the original and a restored copy
// (a fresh trainer that had learned on other episodes first) ingest the same new episodes
// step by step and must score them, update and publish bit for bit alike. State that
// Capture and Restore both skip would pass the round trip above but fail here.
TEST(RoleCheckpoint, RestoredLearnersContinueBitForBitOnTheSameEpisodes) {
  const proto::RunConfig c = Config();
  std::unique_ptr<run::InProcessTrainer> a = Trained(c);
  const proto::Checkpoint in_part = CaptureLearnerCheckpoint(nullptr, &a->intrinsic(), c);
  const proto::Checkpoint ac_part = CaptureLearnerCheckpoint(&a->ac(), nullptr, c);
  proto::RunConfig other = c;
  other.set_seed(77);
  std::unique_ptr<run::InProcessTrainer> b = MakeTrainer(other);
  Play(*b, 2);
  ASSERT_TRUE(RestoreLearnerCheckpoint(in_part, nullptr, &b->intrinsic()).ok());
  ASSERT_TRUE(RestoreLearnerCheckpoint(ac_part, &b->ac(), nullptr).ok());

  actor::ActorOptions ao = run::MakeActorOptions(a->options());
  ao.env_seed = 4242;  // episodes neither trainer has seen
  actor::RolloutActor source(ao);
  ASSERT_TRUE(source.SetWeights(a->ac().Weights()).ok());
  for (int episode = 0; episode < 3; ++episode) {
    ScoredEpisode sa, sb;
    bool ended = false;
    while (!ended) {
      nn::Step step;
      nn::StepInfo info;
      actor::EpisodeStats stats;
      ended = source.StepEnv(0, &step, &info, &stats);
      info.episode += 1000;  // a new stream id for both learners
      EXPECT_EQ(a->intrinsic().Ingest(info, step, &sa), ended);
      EXPECT_EQ(b->intrinsic().Ingest(info, step, &sb), ended);
    }
    ASSERT_EQ(sa.steps.size(), sb.steps.size());
    for (size_t t = 0; t < sa.steps.size(); ++t) {
      ASSERT_EQ(sa.steps[t].r_int, sb.steps[t].r_int) << "episode " << episode << " step " << t;
    }
    EXPECT_EQ(sa.beta, sb.beta);
    const AcReport ra = a->ac().IngestEpisode(sa);
    const AcReport rb = b->ac().IngestEpisode(sb);
    EXPECT_EQ(ra.updates, rb.updates);
    EXPECT_GT(ra.updates, 0);
    ASSERT_TRUE(source.SetWeights(a->ac().Weights()).ok());
  }
  const nn::PolicyWeights wa = a->ac().Weights(), wb = b->ac().Weights();
  EXPECT_EQ(wb.version, wa.version);
  for (int r = 0; r < kRobots; ++r) EXPECT_EQ(wb.robots[r], wa.robots[r]) << "robot " << r;
  EXPECT_EQ(b->ac().sac().agent(2).critic_params.values(),
            a->ac().sac().agent(2).critic_params.values());
  EXPECT_EQ(b->intrinsic().beta(), a->intrinsic().beta());
}

TEST(RoleCheckpoint, ARoleRefusesACheckpointWithoutItsPart) {
  const proto::RunConfig c = Config();
  std::unique_ptr<run::InProcessTrainer> a = Trained(c);
  const proto::Checkpoint in_part = CaptureLearnerCheckpoint(nullptr, &a->intrinsic(), c);
  const proto::Checkpoint ac_part = CaptureLearnerCheckpoint(&a->ac(), nullptr, c);
  std::unique_ptr<run::InProcessTrainer> b = MakeTrainer(c);
  const std::string before = StateBytes(CaptureLearnerCheckpoint(&b->ac(), &b->intrinsic(), c));
  Status s = RestoreLearnerCheckpoint(in_part, &b->ac(), nullptr);
  EXPECT_EQ(s.code(), ErrorCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("no actor-critic part"), std::string::npos) << s.message();
  s = RestoreLearnerCheckpoint(ac_part, nullptr, &b->intrinsic());
  EXPECT_EQ(s.code(), ErrorCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("no intrinsic-learner part"), std::string::npos) << s.message();
  s = RestoreLearnerCheckpoint(ac_part, &b->ac(), &b->intrinsic());  // --role both
  EXPECT_EQ(s.code(), ErrorCode::kFailedPrecondition);
  EXPECT_EQ(StateBytes(CaptureLearnerCheckpoint(&b->ac(), &b->intrinsic(), c)), before)
      << "nothing written by a refused restore";
}

TEST(RoleCheckpoint, MergedPartsRestoreLikeOneBothCheckpoint) {
  const proto::RunConfig c = Config();
  std::unique_ptr<run::InProcessTrainer> a = Trained(c);
  proto::Checkpoint merged = CaptureLearnerCheckpoint(&a->ac(), nullptr, c);
  MergeCheckpointPart(CaptureLearnerCheckpoint(nullptr, &a->intrinsic(), c), &merged);
  EXPECT_EQ(merged.role(), "both");
  const proto::Checkpoint both = CaptureLearnerCheckpoint(&a->ac(), &a->intrinsic(), c);
  EXPECT_EQ(merged.networks_size(), both.networks_size());
  EXPECT_EQ(merged.replays_size(), both.replays_size());
  EXPECT_EQ(CheckpointCounter(merged, "episodes"), a->ac().counters().episodes);
  std::unique_ptr<run::InProcessTrainer> b = MakeTrainer(c);
  ASSERT_TRUE(RestoreLearnerCheckpoint(merged, &b->ac(), &b->intrinsic()).ok());
  EXPECT_EQ(StateBytes(CaptureLearnerCheckpoint(&b->ac(), &b->intrinsic(), c)), StateBytes(both));
  // The in-process trainer's checkpoint holds both parts too.
  std::unique_ptr<run::InProcessTrainer> d = MakeTrainer(c);
  ASSERT_TRUE(RestoreLearnerCheckpoint(CaptureCheckpoint(ViewsOf(*a), c), &d->ac(), nullptr).ok());
  EXPECT_EQ(d->ac().updates(), a->ac().updates());
}

TEST(RoleCheckpoint, PeriodicWritesEveryNEpisodesAndFindsTheNewest) {
  const proto::RunConfig c = Config();
  std::unique_ptr<run::InProcessTrainer> t = MakeTrainer(c);
  const fs::path dir = Dir("periodic");
  PeriodicCheckpointer periodic(c, dir.string(), 2, true, true, 2);
  for (int e = 0; e < 6; ++e) {
    Play(*t, 1);
    periodic.OnActorCritic(&t->ac());  // due at 2, 4, 6: the actor-critic part is taken
    EXPECT_FALSE(fs::exists(dir / ("learner-" + std::to_string(e + 1) + ".ckpt")));
    periodic.OnIntrinsic(&t->intrinsic());  // merged and written here
  }
  EXPECT_EQ(periodic.written(), 3);
  EXPECT_FALSE(fs::exists(dir / "learner-2.ckpt")) << "pruned to the newest 2";
  EXPECT_TRUE(fs::exists(dir / "learner-4.ckpt"));
  ASSERT_TRUE(fs::exists(dir / "learner-6.ckpt"));
  EXPECT_TRUE(fs::equivalent(dir / "learner-6.ckpt", dir / "learner-latest.ckpt"));
  Result<proto::Checkpoint> ck = idl::ReadCheckpoint((dir / "learner-latest.ckpt").string());
  ASSERT_TRUE(ck.ok()) << ck.status().ToString();
  EXPECT_EQ(ck->role(), "both");
  EXPECT_EQ(CheckpointCounter(*ck, "episodes"), 6);
  EXPECT_EQ(ck->counters().policy_version(), t->ac().updates());

  // A folder resolves to the newest checkpoint holding the wanted parts.
  Result<std::string> found = FindLearnerCheckpoint(dir.string(), true, false);
  ASSERT_TRUE(found.ok());
  EXPECT_EQ(fs::path(*found).filename(), "learner-latest.ckpt");
  ASSERT_TRUE(WriteLearnerCheckpoint(dir.string(), "learner-ac", 7,
                                     CaptureLearnerCheckpoint(&t->ac(), nullptr, c), 0).ok());
  found = FindLearnerCheckpoint(dir.parent_path().string() + "/" + dir.filename().string(),
                                false, true);
  ASSERT_TRUE(found.ok());
  EXPECT_EQ(fs::path(*found).filename(), "learner-ac-latest.ckpt");
  EXPECT_EQ(FindLearnerCheckpoint((dir / "nope").string(), true, true).status().code(),
            ErrorCode::kNotFound);
  fs::remove_all(dir);
}

// Polls this process's threads until one sleeps in the kernel opening a FIFO that has no
// other end yet (its wchan), or `timeout` passes.
void WaitForAThreadBlockedOnAFifo(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    for (const auto& task : fs::directory_iterator("/proc/self/task")) {
      std::ifstream in(task.path() / "wchan");
      std::string where;
      std::getline(in, where);
      if (where.find("fifo") != std::string::npos || where == "wait_for_partner") return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// With both roles in one process the intrinsic thread writes the merged file while the
// actor-critic thread reads what was written for its status. A slow disk must not stall
// that status: the actors take a silent learner for a dead one, and the launcher's drain
// for one that has nothing more to ingest (both lost data on a loaded CI machine). The
// write is held in open() on a FIFO where the temporary file goes, for as long as we want.
TEST(RoleCheckpoint, WhatWasWrittenStaysReadableWhileAWriteIsInProgress) {
  const proto::RunConfig c = Config();
  std::unique_ptr<run::InProcessTrainer> t = MakeTrainer(c);
  const fs::path dir = Dir("slow_disk");
  fs::create_directories(dir);
  PeriodicCheckpointer periodic(c, dir.string(), 2, true, true, 0);
  for (int e = 0; e < 2; ++e) {
    Play(*t, 1);
    periodic.OnActorCritic(&t->ac());  // due at 2: the actor-critic part is taken
  }
  const fs::path tmp = dir / "learner-2.ckpt.tmp";
  ASSERT_EQ(::mkfifo(tmp.c_str(), 0600), 0);
  auto write = std::async(std::launch::async, [&] { periodic.OnIntrinsic(&t->intrinsic()); });
  WaitForAThreadBlockedOnAFifo(std::chrono::seconds(5));  // the write is in its open()
  auto marks = std::async(std::launch::async, [&] { return periodic.written_marks(); });
  const bool marks_answered = marks.wait_for(std::chrono::seconds(3)) == std::future_status::ready;
  const bool write_was_running = write.wait_for(std::chrono::seconds(0)) == std::future_status::timeout;
  // Let the write go on (it fails at fsync: a FIFO cannot be synced) before asserting, so
  // a failure here does not leave the test hanging on the futures.
  // Non-blocking open, then blocking reads: a writer that never came does not hang us.
  // Until the write is done: while we hold the FIFO open, its open() returns; reopen in case
  // it came after we found no writer (one non-blocking pass could leave it, and us, waiting).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (write.wait_for(std::chrono::milliseconds(0)) != std::future_status::ready &&
         std::chrono::steady_clock::now() < deadline) {
    const int fd = ::open(tmp.c_str(), O_RDONLY | O_NONBLOCK);
    ASSERT_GE(fd, 0);
    char buf[1 << 16];
    for (int idle = 0; idle < 20; ++idle) {
      const ssize_t n = ::read(fd, buf, sizeof(buf));
      if (n > 0) {
        idle = 0;
        continue;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ::close(fd);
  }
  ASSERT_EQ(write.wait_for(std::chrono::milliseconds(0)), std::future_status::ready)
      << "the checkpoint write never finished";
  write.get();
  EXPECT_TRUE(write_was_running) << "the write should still have been in its open()";
  EXPECT_TRUE(marks_answered) << "written_marks() waited for the write in progress";
  EXPECT_FALSE(marks.get().has_value()) << "nothing was written yet";
  EXPECT_EQ(periodic.written(), 0);
  EXPECT_EQ(periodic.status().code(), ErrorCode::kDataLoss);
  EXPECT_NE(periodic.status().message().find("learner-2.ckpt"), std::string::npos)
      << periodic.status().message();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cemrrl::learner
