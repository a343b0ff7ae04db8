#include "cemrrl/replay/rate_limiter.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace cemrrl::replay {
namespace {

using std::chrono::milliseconds;

TEST(RateLimiter, BlocksSamplingBeforeMinSize) {
  RateLimiter rl(1.0, 5, 10.0);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(rl.CanInsert(1));
    rl.Insert(1);
    EXPECT_FALSE(rl.CanSample(1)) << "size " << i + 1;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Status s = rl.AwaitSample(1, milliseconds(30));
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_EQ(s.code(), ErrorCode::kUnavailable);
  EXPECT_GE(waited, milliseconds(25));
  EXPECT_EQ(rl.counters().samples, 0u);  // a timed-out wait records nothing
  rl.Insert(1);
  EXPECT_TRUE(rl.CanSample(1));
  EXPECT_TRUE(rl.AwaitSample(1, milliseconds(0)).ok());
}

TEST(RateLimiter, BlocksInsertWhenTooFarAheadOfTheRatio) {
  // spi 2, min size 1, error buffer 2: offset 2, diff must stay in [0, 4].
  RateLimiter rl(2.0, 1, 2.0);
  rl.Insert(1);  // diff 2 (allowed: filling to min size)
  EXPECT_TRUE(rl.CanInsert(1));
  rl.Insert(1);  // diff 4
  EXPECT_FALSE(rl.CanInsert(1));
  EXPECT_EQ(rl.AwaitInsert(1, milliseconds(10)).code(), ErrorCode::kUnavailable);
  rl.Sample(2);  // diff 2
  EXPECT_TRUE(rl.CanInsert(1));
  EXPECT_TRUE(rl.CanSample(2));
  EXPECT_FALSE(rl.CanSample(3));  // would take diff to -1 < 0
  const RateLimiterCounters c = rl.counters();
  EXPECT_EQ(c.inserts, 2u);
  EXPECT_EQ(c.samples, 2u);
  EXPECT_DOUBLE_EQ(c.diff, 2.0);
  EXPECT_EQ(c.insert_waits, 1u);
}

TEST(RateLimiter, InsertReleasesABlockedSampler) {
  RateLimiter rl(1.0, 3, 1.0);
  std::atomic<bool> done{false};
  Status result = Internal("not run");
  std::thread sampler([&] {
    result = rl.AwaitSample(1, milliseconds(5000));
    done = true;
  });
  std::this_thread::sleep_for(milliseconds(20));
  EXPECT_FALSE(done.load());
  rl.Insert(3);
  sampler.join();
  EXPECT_TRUE(result.ok()) << result.ToString();
  EXPECT_EQ(rl.counters().samples, 1u);
  EXPECT_EQ(rl.counters().sample_waits, 1u);
}

TEST(RateLimiter, CancelReleasesWaiters) {
  RateLimiter rl(1.0, 10, 1.0);
  Status result;
  std::thread sampler([&] { result = rl.AwaitSample(1, milliseconds(5000)); });
  std::this_thread::sleep_for(milliseconds(10));
  rl.Cancel();
  sampler.join();
  EXPECT_EQ(result.code(), ErrorCode::kUnavailable);
  EXPECT_EQ(rl.AwaitInsert(1, milliseconds(5000)).code(), ErrorCode::kUnavailable);
}

TEST(RateLimiter, ProducerConsumerKeepTheRatio) {
  constexpr double kSpi = 2.0, kBuffer = 4.0;
  constexpr int64_t kMin = 5;
  RateLimiter rl(kSpi, kMin, kBuffer);
  constexpr int kInserts = 2000;
  std::atomic<bool> violated{false};
  std::thread producer([&] {
    for (int i = 0; i < kInserts; ++i) ASSERT_TRUE(rl.AwaitInsert(1, milliseconds(5000)).ok());
  });
  std::thread consumer([&] {
    for (int i = 0; i < (kInserts - kMin) * 2; ++i) {
      ASSERT_TRUE(rl.AwaitSample(1, milliseconds(5000)).ok());
      const double diff = rl.counters().diff;
      if (diff < kSpi * kMin - kBuffer || diff > kSpi * kMin + kBuffer) violated = true;
    }
  });
  producer.join();
  consumer.join();
  EXPECT_FALSE(violated.load());
  EXPECT_EQ(rl.counters().inserts, static_cast<uint64_t>(kInserts));
  EXPECT_EQ(rl.counters().samples, static_cast<uint64_t>((kInserts - kMin) * 2));
}

}  // namespace
}  // namespace cemrrl::replay
