#include "cemrrl/replay/rate_limiter.h"

#include <algorithm>
#include <string>

#include "cemrrl/base/check.h"

namespace cemrrl::replay {

RateLimiter::RateLimiter(double samples_per_insert, int64_t min_size_to_sample,
                         double error_buffer)
    : spi_(samples_per_insert),
      min_size_(min_size_to_sample),
      min_diff_(samples_per_insert * static_cast<double>(min_size_to_sample) - error_buffer),
      max_diff_(samples_per_insert * static_cast<double>(min_size_to_sample) + error_buffer) {
  CEMRRL_CHECK(samples_per_insert > 0.0);
  CEMRRL_CHECK(min_size_to_sample >= 1);
  CEMRRL_CHECK_MSG(error_buffer >= std::max(1.0, samples_per_insert),
                   "error_buffer %g < max(1, samples_per_insert %g)", error_buffer,
                   samples_per_insert);
}

bool RateLimiter::CanInsertLocked(int64_t n) const {
  const int64_t size = static_cast<int64_t>(c_.inserts - c_.deletes);
  // Filling up to the minimum size is always allowed, or sampling could never start.
  if (size + n <= min_size_) return true;
  return c_.diff + static_cast<double>(n) * spi_ <= max_diff_;
}

bool RateLimiter::CanSampleLocked(int64_t n) const {
  const int64_t size = static_cast<int64_t>(c_.inserts - c_.deletes);
  if (size < min_size_) return false;
  return c_.diff - static_cast<double>(n) >= min_diff_;
}

bool RateLimiter::CanInsert(int64_t n) const {
  std::lock_guard<std::mutex> lock(mu_);
  return CanInsertLocked(n);
}

bool RateLimiter::CanSample(int64_t n) const {
  std::lock_guard<std::mutex> lock(mu_);
  return CanSampleLocked(n);
}

void RateLimiter::Insert(int64_t n) {
  CEMRRL_CHECK(n >= 0);
  {
    std::lock_guard<std::mutex> lock(mu_);
    c_.inserts += static_cast<uint64_t>(n);
    c_.diff += static_cast<double>(n) * spi_;
  }
  cv_.notify_all();
}

void RateLimiter::Sample(int64_t n) {
  CEMRRL_CHECK(n >= 0);
  {
    std::lock_guard<std::mutex> lock(mu_);
    c_.samples += static_cast<uint64_t>(n);
    c_.diff -= static_cast<double>(n);
  }
  cv_.notify_all();
}

void RateLimiter::Delete(int64_t n) {
  CEMRRL_CHECK(n >= 0);
  {
    std::lock_guard<std::mutex> lock(mu_);
    CEMRRL_CHECK(c_.deletes + static_cast<uint64_t>(n) <= c_.inserts);
    c_.deletes += static_cast<uint64_t>(n);
  }
  cv_.notify_all();
}

Status RateLimiter::Await(bool insert, int64_t n, std::chrono::milliseconds timeout) {
  CEMRRL_CHECK(n >= 0);
  std::unique_lock<std::mutex> lock(mu_);
  const auto ready = [&] {
    return cancelled_ || (insert ? CanInsertLocked(n) : CanSampleLocked(n));
  };
  if (!ready()) {
    ++(insert ? c_.insert_waits : c_.sample_waits);
    if (!cv_.wait_for(lock, timeout, ready)) {
      return Unavailable(std::string("rate limiter: ") + (insert ? "insert" : "sample") +
                         " of " + std::to_string(n) + " timed out after " +
                         std::to_string(timeout.count()) + " ms");
    }
  }
  if (cancelled_) return Unavailable("rate limiter cancelled");
  if (insert) {
    c_.inserts += static_cast<uint64_t>(n);
    c_.diff += static_cast<double>(n) * spi_;
  } else {
    c_.samples += static_cast<uint64_t>(n);
    c_.diff -= static_cast<double>(n);
  }
  lock.unlock();
  cv_.notify_all();
  return OkStatus();
}

Status RateLimiter::AwaitInsert(int64_t n, std::chrono::milliseconds timeout) {
  return Await(true, n, timeout);
}

Status RateLimiter::AwaitSample(int64_t n, std::chrono::milliseconds timeout) {
  return Await(false, n, timeout);
}

void RateLimiter::Cancel() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    cancelled_ = true;
  }
  cv_.notify_all();
}

RateLimiterCounters RateLimiter::counters() const {
  std::lock_guard<std::mutex> lock(mu_);
  return c_;
}

}  // namespace cemrrl::replay
