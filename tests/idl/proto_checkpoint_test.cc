#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/base/hash.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace cemrrl::idl {
namespace {

proto::Checkpoint MakeCheckpoint() {
  proto::Checkpoint ck;
  ck.set_role("actor_critic");
  ck.mutable_config()->set_run_id("ckpt-test");
  ck.mutable_config()->mutable_sac()->set_batch_size(32);
  proto::NetworkParams* net = ck.add_networks();
  net->set_name("actor/0");
  net->set_fingerprint(0x1234abcdULL);
  for (int i = 0; i < 5000; ++i) net->add_params(0.001f * static_cast<float>(i) - 1.0f);
  proto::AdamState* adam = ck.add_optimizers();
  adam->set_name("actor/0");
  adam->set_step(77);
  for (int i = 0; i < 5000; ++i) {
    adam->add_m(0.5f * static_cast<float>(i));
    adam->add_v(0.25f);
  }
  proto::Scalar* s = ck.add_scalars();
  s->set_name("log_beta");
  s->set_value(-4.6);
  ck.mutable_counters()->set_episodes(12);
  ck.mutable_counters()->set_ac_updates(3);
  Rng rng(42);
  rng.Normal();  // leaves a cached spare in the snapshot
  *ck.add_rngs() = RngStateToProto("learner", rng.snapshot());
  return ck;
}

std::string TempPath(const std::string& name) { return ::testing::TempDir() + "/" + name; }

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteAll(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(ProtoCheckpoint, RoundTripIsExact) {
  const std::string path = TempPath("round.ckpt");
  const proto::Checkpoint ck = MakeCheckpoint();
  ASSERT_TRUE(WriteCheckpointAtomic(path, ck).ok());
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const Result<proto::Checkpoint> back = ReadCheckpoint(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->format_version(), kCheckpointFormatVersion);
  proto::Checkpoint expected = ck;
  expected.set_format_version(kCheckpointFormatVersion);
  EXPECT_EQ(back->SerializeAsString(), expected.SerializeAsString());
  EXPECT_EQ(back->networks(0).params(4999), ck.networks(0).params(4999));
}

TEST(ProtoCheckpoint, RngStateRestoresTheSameStream) {
  Rng a(9);
  a.Normal();
  const Result<Rng::Snapshot> snap = RngStateFromProto(RngStateToProto("x", a.snapshot()));
  ASSERT_TRUE(snap.ok());
  Rng b(0);
  b.restore(*snap);
  EXPECT_EQ(a.Normal(), b.Normal());  // the cached spare
  EXPECT_EQ(a.Next(), b.Next());
  proto::RngState short_state;
  short_state.add_s(1);
  EXPECT_EQ(RngStateFromProto(short_state).status().code(), ErrorCode::kDataLoss);
}

TEST(ProtoCheckpoint, OverwriteReplacesAtomically) {
  const std::string path = TempPath("over.ckpt");
  proto::Checkpoint ck = MakeCheckpoint();
  ASSERT_TRUE(WriteCheckpointAtomic(path, ck).ok());
  ck.mutable_counters()->set_episodes(13);
  ASSERT_TRUE(WriteCheckpointAtomic(path, ck).ok());
  const Result<proto::Checkpoint> back = ReadCheckpoint(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->counters().episodes(), 13);
}

// A write that fails (here the rename, onto a folder) leaves no partial .tmp behind: on a
// full disk it would hold the space the next checkpoint needs.
TEST(ProtoCheckpoint, AFailedWriteLeavesNoTemporary) {
  const std::string path = TempPath("taken.ckpt");
  std::filesystem::create_directories(path + "/inside");
  EXPECT_FALSE(WriteCheckpointAtomic(path, MakeCheckpoint()).ok());
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  std::filesystem::remove_all(path);
}

TEST(ProtoCheckpoint, TruncatedFilesAreDataLoss) {
  const std::string path = TempPath("full.ckpt");
  ASSERT_TRUE(WriteCheckpointAtomic(path, MakeCheckpoint()).ok());
  const std::string bytes = ReadAll(path);
  const std::string cut = TempPath("cut.ckpt");
  for (size_t len : {size_t{0}, size_t{5}, size_t{31}, size_t{32}, size_t{33}, bytes.size() / 2,
                     bytes.size() - 1}) {
    WriteAll(cut, bytes.substr(0, len));
    const Result<proto::Checkpoint> r = ReadCheckpoint(cut);
    ASSERT_FALSE(r.ok()) << "length " << len;
    EXPECT_EQ(r.status().code(), ErrorCode::kDataLoss) << len << ": " << r.status().message();
    EXPECT_NE(r.status().message().find(cut), std::string::npos) << r.status().message();
  }
}

TEST(ProtoCheckpoint, FlippedByteAndWrongMagicAreDataLoss) {
  const std::string path = TempPath("flip.ckpt");
  ASSERT_TRUE(WriteCheckpointAtomic(path, MakeCheckpoint()).ok());
  const std::string bytes = ReadAll(path);
  for (size_t at : {size_t{40}, bytes.size() / 2, bytes.size() - 1}) {
    std::string bad = bytes;
    bad[at] = static_cast<char>(bad[at] ^ 0x10);
    WriteAll(path, bad);
    const Result<proto::Checkpoint> r = ReadCheckpoint(path);
    ASSERT_FALSE(r.ok()) << "flip at " << at;
    EXPECT_EQ(r.status().code(), ErrorCode::kDataLoss);
    EXPECT_NE(r.status().message().find("checksum"), std::string::npos) << r.status().message();
  }
  std::string magic = bytes;
  magic[0] = 'X';
  WriteAll(path, magic);
  const Result<proto::Checkpoint> r = ReadCheckpoint(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kDataLoss);
  EXPECT_NE(r.status().message().find("magic"), std::string::npos) << r.status().message();
}

TEST(ProtoCheckpoint, MissingFileIsNotFound) {
  const std::string path = TempPath("nope.ckpt");
  const Result<proto::Checkpoint> r = ReadCheckpoint(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kNotFound);
  EXPECT_NE(r.status().message().find(path), std::string::npos);
}

TEST(ProtoCheckpoint, Fnv1a64KnownVectors) {
  // Published FNV-1a 64 test vectors.
  EXPECT_EQ(Fnv1a64("", 0), 0xcbf29ce484222325ULL);
  EXPECT_EQ(Fnv1a64("a", 1), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a64("foobar", 6), 0x85944171f73967e8ULL);
}

TEST(ProtoCheckpoint, PayloadsOver64MegabytesRoundTrip) {
  // Checkpoints with replay snapshots exceed protobuf's historical 64 MB parse limit.
  const std::string path = TempPath("big.ckpt");
  proto::Checkpoint ck;
  proto::ReplaySnapshot* r = ck.add_replays();
  r->set_name("ac");
  r->mutable_data()->assign(70u << 20, '\0');
  for (size_t i = 0; i < r->data().size(); i += 4093) (*r->mutable_data())[i] = char(i % 251);
  r->set_warmup_progress(12);
  ASSERT_TRUE(WriteCheckpointAtomic(path, ck).ok());
  Result<proto::Checkpoint> back = ReadCheckpoint(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->replays_size(), 1);
  EXPECT_EQ(back->replays(0).data(), r->data());
  EXPECT_EQ(back->replays(0).warmup_progress(), 12);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace cemrrl::idl
