#include "cemrrl/replay/transition_buffer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <vector>

namespace cemrrl::replay {
namespace {

constexpr size_t kDim = 3;

// A record that encodes where it came from: (episode id, step, marker).
std::vector<float> Rec(uint64_t ep, uint32_t t) {
  return {static_cast<float>(ep), static_cast<float>(t), 7.0f};
}

std::vector<float> Episode(uint64_t ep, uint32_t len) {
  std::vector<float> out;
  for (uint32_t t = 0; t < len; ++t) {
    const std::vector<float> r = Rec(ep, t);
    out.insert(out.end(), r.begin(), r.end());
  }
  return out;
}

// Slots per episode id currently stored in the ring.
std::map<uint64_t, size_t> StoredCounts(const TransitionBuffer& buf) {
  std::map<uint64_t, size_t> counts;
  for (size_t i = 0; i < buf.size(); ++i) ++counts[buf.episode_id(i)];
  return counts;
}

// Every trajectory sample must come from an episode whose `len` steps are all still stored,
// and the record must match the slot's metadata.
std::set<uint64_t> CheckTrajectorySamples(const TransitionBuffer& buf,
                                          const std::map<uint64_t, uint32_t>& lengths) {
  Rng rng(11);
  std::vector<size_t> idx(4000);
  buf.SampleTrajectoryUniform(idx.size(), rng, idx);
  const std::map<uint64_t, size_t> stored = StoredCounts(buf);
  std::set<uint64_t> seen;
  for (size_t i : idx) {
    const uint64_t ep = buf.episode_id(i);
    const std::span<const float> r = buf.record(i);
    EXPECT_EQ(r[0], static_cast<float>(ep));
    EXPECT_EQ(r[1], static_cast<float>(buf.step(i)));
    EXPECT_EQ(stored.at(ep), lengths.at(ep)) << "episode " << ep << " partially evicted";
    seen.insert(ep);
  }
  return seen;
}

TEST(TransitionBuffer, InsertAndRead) {
  TransitionBuffer buf(8, kDim);
  buf.InsertEpisode(5, Episode(5, 3));
  EXPECT_EQ(buf.size(), 3u);
  EXPECT_EQ(buf.num_episodes(), 1u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(buf.episode_id(i), 5u);
    EXPECT_EQ(buf.step(i), i);
    EXPECT_EQ(buf.record(i)[1], static_cast<float>(i));
  }
}

TEST(TransitionBuffer, OpenEpisodeIsNotTrajectorySampledUntilEnded) {
  TransitionBuffer buf(8, kDim);
  buf.Insert(1, 0, Rec(1, 0));
  buf.Insert(1, 1, Rec(1, 1));
  EXPECT_EQ(buf.num_episodes(), 0u);
  EXPECT_EQ(buf.size(), 2u);
  buf.EndEpisode(1);
  EXPECT_EQ(buf.num_episodes(), 1u);
}

TEST(TransitionBuffer, WrapAroundDropsPartiallyEvictedEpisodes) {
  TransitionBuffer buf(10, kDim);
  std::map<uint64_t, uint32_t> lengths;
  // Lengths 3,4,5,3,4,5,...: the ring wraps many times at unaligned boundaries.
  for (uint64_t ep = 0; ep < 40; ++ep) {
    const uint32_t len = 3 + static_cast<uint32_t>(ep % 3);
    lengths[ep] = len;
    buf.InsertEpisode(ep, Episode(ep, len));
    EXPECT_EQ(buf.size(), std::min<size_t>(10, buf.total_inserted()));
    // Indexed episodes = the most recent whole episodes that fit in the last 10 slots.
    size_t expect = 0, used = 0;
    for (int64_t k = static_cast<int64_t>(ep); k >= 0; --k) {
      used += lengths[static_cast<uint64_t>(k)];
      if (used > 10) break;
      ++expect;
    }
    ASSERT_EQ(buf.num_episodes(), expect) << "after episode " << ep;
    const std::set<uint64_t> seen = CheckTrajectorySamples(buf, lengths);
    EXPECT_EQ(seen.size(), expect);
    EXPECT_EQ(*seen.rbegin(), ep);
  }
  EXPECT_GT(buf.dropped_episodes(), 30u);
}

TEST(TransitionBuffer, InterleavedStreamsAndEviction) {
  TransitionBuffer buf(12, kDim);
  std::map<uint64_t, uint32_t> lengths{{1, 4}, {2, 4}, {3, 4}, {4, 2}};
  for (uint32_t t = 0; t < 4; ++t) {
    buf.Insert(1, t, Rec(1, t));
    buf.Insert(2, t, Rec(2, t));
  }
  buf.EndEpisode(2);
  buf.EndEpisode(1);
  EXPECT_EQ(buf.num_episodes(), 2u);
  for (uint32_t t = 0; t < 4; ++t) buf.Insert(3, t, Rec(3, t));
  buf.EndEpisode(3);
  EXPECT_EQ(buf.num_episodes(), 3u);
  EXPECT_EQ(CheckTrajectorySamples(buf, lengths).size(), 3u);
  // Two more transitions overwrite the oldest two slots: episode 1 step 0, episode 2 step 0.
  buf.InsertEpisode(4, Episode(4, 2));
  EXPECT_EQ(buf.num_episodes(), 2u);
  const std::set<uint64_t> seen = CheckTrajectorySamples(buf, lengths);
  EXPECT_EQ(seen, (std::set<uint64_t>{3, 4}));
}

TEST(TransitionBuffer, GapsAndOversizedEpisodesAreNotIndexed) {
  TransitionBuffer buf(6, kDim);
  buf.Insert(1, 0, Rec(1, 0));
  buf.Insert(1, 2, Rec(1, 2));  // step 1 lost
  buf.EndEpisode(1);
  buf.Insert(2, 3, Rec(2, 3));  // starts mid-episode
  buf.EndEpisode(2);
  EXPECT_EQ(buf.num_episodes(), 0u);
  EXPECT_EQ(buf.dropped_episodes(), 2u);
  buf.InsertEpisode(3, Episode(3, 7));  // longer than the ring: evicts itself
  EXPECT_EQ(buf.num_episodes(), 0u);
  buf.InsertEpisode(4, Episode(4, 2));
  EXPECT_EQ(buf.num_episodes(), 1u);
  EXPECT_EQ(buf.size(), 6u);
}

TEST(TransitionBuffer, AbandonedEpisodesLeaveTheIndexButKeepTheirData) {
  TransitionBuffer buf(16, kDim);
  buf.Insert(1, 0, Rec(1, 0));
  buf.Insert(2, 0, Rec(2, 0));
  EXPECT_EQ(buf.num_open_episodes(), 2u);
  buf.AbandonEpisode(1);
  EXPECT_EQ(buf.num_open_episodes(), 1u);
  buf.Insert(2, 1, Rec(2, 1));
  buf.EndEpisode(2);
  buf.EndEpisode(1);  // already forgotten: ignored
  EXPECT_EQ(buf.num_open_episodes(), 0u);
  EXPECT_EQ(buf.num_episodes(), 1u);
  EXPECT_EQ(buf.size(), 3u);
  EXPECT_EQ(buf.dropped_episodes(), 1u);
  Rng rng(1);
  std::vector<size_t> idx(200);
  buf.SampleTrajectoryUniform(idx.size(), rng, idx);
  for (size_t i : idx) EXPECT_EQ(buf.episode_id(i), 2u);
}

TEST(TransitionBuffer, TransitionUniformHitsEverySlotEqually) {
  constexpr size_t kCap = 1000, kDraws = 200000;
  TransitionBuffer buf(kCap, kDim);
  for (uint64_t ep = 0; ep < 300; ++ep) buf.InsertEpisode(ep, Episode(ep, 1 + ep % 9));
  ASSERT_EQ(buf.size(), kCap);
  Rng rng(3);
  std::vector<size_t> idx(kDraws);
  buf.SampleTransitions(kDraws, rng, idx);
  std::vector<double> count(kCap, 0.0);
  for (size_t i : idx) count[i] += 1.0;
  const double expected = static_cast<double>(kDraws) / kCap;
  double chi2 = 0.0;
  for (double c : count) {
    chi2 += (c - expected) * (c - expected) / expected;
    EXPECT_NEAR(c, expected, 6.0 * std::sqrt(expected));  // per-bucket 6-sigma bound
  }
  // df = 999: mean 999, sd ~44.7; accept within 5 sd.
  EXPECT_LT(chi2, 999.0 + 5.0 * std::sqrt(2.0 * 999.0));
  EXPECT_GT(chi2, 999.0 - 5.0 * std::sqrt(2.0 * 999.0));
}

TEST(TransitionBuffer, TrajectoryUniformIsEpisodeThenStepUniform) {
  constexpr size_t kEpisodes = 50, kDraws = 200000;
  TransitionBuffer buf(2000, kDim);
  for (uint64_t ep = 0; ep < kEpisodes; ++ep) {
    buf.InsertEpisode(ep, Episode(ep, static_cast<uint32_t>(ep + 1)));  // lengths 1..50
  }
  Rng rng(5);
  std::vector<size_t> idx(kDraws);
  buf.SampleTrajectoryUniform(kDraws, rng, idx);
  std::vector<double> per_ep(kEpisodes, 0.0);
  std::vector<std::vector<double>> per_step(kEpisodes);
  for (size_t e = 0; e < kEpisodes; ++e) per_step[e].assign(e + 1, 0.0);
  for (size_t i : idx) {
    per_ep[buf.episode_id(i)] += 1.0;
    per_step[buf.episode_id(i)][buf.step(i)] += 1.0;
  }
  // Episodes equally likely regardless of length (transition-uniform would give 1/1275 vs
  // 50/1275, failing this by far). df = 49.
  const double expected = static_cast<double>(kDraws) / kEpisodes;
  double chi2_ep = 0.0;
  for (double c : per_ep) chi2_ep += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2_ep, 49.0 + 5.0 * std::sqrt(98.0));
  // Steps uniform within each episode, given its count. df = sum(L - 1) = 1225.
  double chi2_step = 0.0, df = 0.0;
  for (size_t e = 0; e < kEpisodes; ++e) {
    const double exp_step = per_ep[e] / static_cast<double>(e + 1);
    for (double c : per_step[e]) chi2_step += (c - exp_step) * (c - exp_step) / exp_step;
    df += static_cast<double>(e);
  }
  EXPECT_LT(chi2_step, df + 5.0 * std::sqrt(2.0 * df));
  EXPECT_GT(chi2_step, df - 5.0 * std::sqrt(2.0 * df));
}

TEST(TransitionBuffer, SamplingIsDeterministicGivenTheSeed) {
  TransitionBuffer buf(64, kDim);
  for (uint64_t ep = 0; ep < 20; ++ep) buf.InsertEpisode(ep, Episode(ep, 1 + ep % 5));
  const auto draw = [&](uint64_t seed, bool traj) {
    Rng rng(seed);
    std::vector<size_t> idx(500);
    if (traj) {
      buf.SampleTrajectoryUniform(idx.size(), rng, idx);
    } else {
      buf.SampleTransitions(idx.size(), rng, idx);
    }
    return idx;
  };
  EXPECT_EQ(draw(9, true), draw(9, true));
  EXPECT_EQ(draw(9, false), draw(9, false));
  EXPECT_NE(draw(9, true), draw(10, true));
  EXPECT_NE(draw(9, false), draw(10, false));
}

}  // namespace
}  // namespace cemrrl::replay
