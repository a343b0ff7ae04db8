// TransitionBuffer snapshots (checkpoints): a restored buffer holds the same records, index and
// counters and samples the same slots as the original from then on, through further inserts
// and evictions; truncated, corrupt or mismatched snapshots are refused untouched.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cemrrl/replay/transition_buffer.h"

namespace cemrrl::replay {
namespace {

constexpr size_t kDim = 3;

std::vector<float> Rec(uint64_t ep, uint32_t t) {
  return {static_cast<float>(ep), static_cast<float>(t), 0.25f * static_cast<float>(ep + t)};
}

// Episodes of varying length (wraps a capacity-40 ring), one left open, one with a gap.
void Fill(TransitionBuffer* b, uint64_t first, uint64_t count) {
  for (uint64_t ep = first; ep < first + count; ++ep) {
    const uint32_t len = 3 + static_cast<uint32_t>(ep % 5);
    for (uint32_t t = 0; t < len; ++t) {
      if (ep % 7 == 3 && t == 1) continue;  // a gap: kept for transitions, never indexed
      b->Insert(ep, t, Rec(ep, t));
    }
    if (ep % 6 != 5) b->EndEpisode(ep);  // every sixth stays open
  }
}

std::string Snap(const TransitionBuffer& b) {
  std::string s;
  b.AppendSnapshot(&s);
  return s;
}

// Both buffers draw the same slots with equal RNGs, and those slots hold equal records.
void ExpectSameSampling(const TransitionBuffer& a, const TransitionBuffer& b, uint64_t seed) {
  Rng ra(seed), rb(seed);
  std::vector<size_t> sa(64), sb(64);
  a.SampleTrajectoryUniform(64, ra, sa);
  b.SampleTrajectoryUniform(64, rb, sb);
  EXPECT_EQ(sa, sb);
  a.SampleTransitions(64, ra, sa);
  b.SampleTransitions(64, rb, sb);
  EXPECT_EQ(sa, sb);
  for (size_t i : sa) {
    const std::span<const float> x = a.record(i), y = b.record(i);
    EXPECT_EQ(std::vector<float>(x.begin(), x.end()), std::vector<float>(y.begin(), y.end()));
    EXPECT_EQ(a.episode_id(i), b.episode_id(i));
    EXPECT_EQ(a.step(i), b.step(i));
  }
}

TEST(TransitionBufferSnapshot, RoundTripContinuesIdenticallyThroughEviction) {
  TransitionBuffer a(40, kDim);
  Fill(&a, 0, 14);  // > 40 transitions: wrapped, some episodes evicted
  ASSERT_EQ(a.size(), 40u);
  ASSERT_GT(a.dropped_episodes(), 0u);
  ASSERT_GT(a.num_open_episodes(), 0u);
  const std::string s = Snap(a);
  EXPECT_LT(s.size(), 40 * (kDim * 4 + 12) + 64 + 24 * 14 + 8 * 60);  // compact
  TransitionBuffer b(40, kDim);
  Fill(&b, 100, 3);  // prior contents are replaced entirely
  ASSERT_TRUE(b.RestoreSnapshot(s).ok());
  EXPECT_EQ(Snap(b), s);
  EXPECT_EQ(b.size(), a.size());
  EXPECT_EQ(b.num_episodes(), a.num_episodes());
  EXPECT_EQ(b.num_open_episodes(), a.num_open_episodes());
  EXPECT_EQ(b.total_inserted(), a.total_inserted());
  EXPECT_EQ(b.dropped_episodes(), a.dropped_episodes());
  ExpectSameSampling(a, b, 5);
  // Open episodes continue, new ones evict old ones: both stay identical.
  for (TransitionBuffer* x : {&a, &b}) {
    x->Insert(11, 8, Rec(11, 8));  // ep 11 is open (11 % 6 == 5) with 4 steps: a gap
    x->EndEpisode(11);
    Fill(x, 14, 9);
  }
  EXPECT_EQ(Snap(a), Snap(b));
  ExpectSameSampling(a, b, 6);
}

TEST(TransitionBufferSnapshot, PartlyFilledBufferStoresOnlyTheOccupiedSlots) {
  TransitionBuffer a(100000, kDim), b(100000, kDim);
  Fill(&a, 0, 4);
  const std::string s = Snap(a);
  EXPECT_LT(s.size(), 2000u);  // not 100000 slots
  ASSERT_TRUE(b.RestoreSnapshot(s).ok());
  EXPECT_EQ(Snap(b), s);
  ExpectSameSampling(a, b, 7);
  TransitionBuffer empty(100000, kDim), empty2(100000, kDim);
  ASSERT_TRUE(empty2.RestoreSnapshot(Snap(empty)).ok());
  EXPECT_EQ(empty2.size(), 0u);
}

TEST(TransitionBufferSnapshot, TruncatedCorruptOrMismatchedSnapshotsAreRefusedUntouched) {
  TransitionBuffer a(40, kDim);
  Fill(&a, 0, 9);
  const std::string s = Snap(a);
  TransitionBuffer b(40, kDim);
  Fill(&b, 50, 2);
  const std::string before = Snap(b);
  for (size_t cut : {size_t{0}, size_t{10}, size_t{40}, s.size() / 2, s.size() - 1}) {
    const Status st = b.RestoreSnapshot(std::string_view(s).substr(0, cut));
    ASSERT_FALSE(st.ok()) << cut;
    EXPECT_EQ(st.code(), ErrorCode::kDataLoss) << cut;
    EXPECT_NE(st.message().find("truncated"), std::string::npos) << st.message();
    EXPECT_EQ(Snap(b), before);
  }
  std::string trailing = s + "x";
  EXPECT_EQ(b.RestoreSnapshot(trailing).code(), ErrorCode::kDataLoss);
  std::string magic = s;
  magic[0] = 'X';
  EXPECT_EQ(b.RestoreSnapshot(magic).code(), ErrorCode::kDataLoss);
  // An episode position pointing at another episode's slot (the last word of the file).
  std::string bad_pos = s;
  bad_pos[bad_pos.size() - 8] ^= 0x01;
  EXPECT_EQ(b.CheckSnapshot(bad_pos).code(), ErrorCode::kDataLoss);
  EXPECT_EQ(Snap(b), before);
  TransitionBuffer other_cap(41, kDim), other_dim(40, kDim + 1);
  EXPECT_EQ(other_cap.RestoreSnapshot(s).code(), ErrorCode::kFailedPrecondition);
  EXPECT_EQ(other_dim.RestoreSnapshot(s).code(), ErrorCode::kFailedPrecondition);
  EXPECT_TRUE(b.CheckSnapshot(s).ok());
}

}  // namespace
}  // namespace cemrrl::replay
