// Samples-per-insert rate limiter with Reverb's SampleToInsertRatio semantics. A "sample" is
// whatever the learner counts against an insert (docs/architecture.md §5: one update per
// ingested step for the intrinsic learner, one per ingested episode for the actor-critic
// learner).
// With diff = inserts * samples_per_insert - samples and
// offset = samples_per_insert * min_size_to_sample:
//   sampling n is allowed when size >= min_size_to_sample and diff - n >= offset - error_buffer;
//   inserting n is allowed when size + n <= min_size_to_sample or
//                               diff + n * spi <= offset + error_buffer.
// Thread-safe: every method takes the internal mutex; Await* block on a condition variable.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "cemrrl/base/result.h"

namespace cemrrl::replay {

struct RateLimiterCounters {
  uint64_t inserts = 0;
  uint64_t samples = 0;
  uint64_t deletes = 0;
  uint64_t insert_waits = 0;  // Await calls that had to block at least once
  uint64_t sample_waits = 0;
  double diff = 0.0;  // inserts * samples_per_insert - samples
};

class RateLimiter {
 public:
  // samples_per_insert > 0, min_size_to_sample >= 1, error_buffer >= max(1, samples_per_insert)
  // (smaller buffers can deadlock a single inserter + sampler pair; CHECKed).
  RateLimiter(double samples_per_insert, int64_t min_size_to_sample, double error_buffer);

  bool CanInsert(int64_t n) const;
  bool CanSample(int64_t n) const;
  // Bookkeeping (never blocks; the caller decided to go ahead). Wakes waiters.
  void Insert(int64_t n);
  void Sample(int64_t n);
  // Items removed from the buffer (ring eviction); lowers the size used by min_size_to_sample.
  void Delete(int64_t n);

  // Block until CanInsert(n) / CanSample(n), then record it atomically. Returns Unavailable on
  // timeout or after Cancel(); nothing is recorded then.
  Status AwaitInsert(int64_t n, std::chrono::milliseconds timeout);
  Status AwaitSample(int64_t n, std::chrono::milliseconds timeout);
  // Releases every current and future waiter with Unavailable (shutdown).
  void Cancel();

  RateLimiterCounters counters() const;
  double samples_per_insert() const { return spi_; }

 private:
  bool CanInsertLocked(int64_t n) const;
  bool CanSampleLocked(int64_t n) const;
  Status Await(bool insert, int64_t n, std::chrono::milliseconds timeout);

  const double spi_;
  const int64_t min_size_;
  const double min_diff_, max_diff_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  RateLimiterCounters c_;
  bool cancelled_ = false;
};

}  // namespace cemrrl::replay
