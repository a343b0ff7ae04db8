#include <pthread.h>
#include <spdlog/spdlog.h>

#include "cemrrl/idl/bridge.h"
#include "roles.h"

namespace cemrrl::run {

WeightsPublisher::WeightsPublisher(idl::Writer<idl::PolicyWeightsMsg> writer, std::string run_id,
                                   uint64_t instance)
    : writer_(std::move(writer)),
      run_id_(std::move(run_id)),
      instance_(instance),
      thread_([this] { Loop(); }) {}

WeightsPublisher::~WeightsPublisher() { Stop(); }

void WeightsPublisher::Offer(nn::PolicyWeights weights) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (pending_) ++superseded_;
    pending_ = std::move(weights);
  }
  cv_.notify_one();
}

void WeightsPublisher::Stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ && !thread_.joinable()) return;
    stopping_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
}

int64_t WeightsPublisher::published_version() const {
  std::lock_guard<std::mutex> lock(mu_);
  return published_;
}

int64_t WeightsPublisher::superseded() const {
  std::lock_guard<std::mutex> lock(mu_);
  return superseded_;
}

void WeightsPublisher::Loop() {
  pthread_setname_np(pthread_self(), "weights-pub");  // per-thread CPU in bench / top -H
  for (;;) {
    nn::PolicyWeights w;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return pending_.has_value() || stopping_; });
      if (!pending_) return;  // stopping with nothing left to publish
      w = std::move(*pending_);
      pending_.reset();
    }
    idl::PolicyWeightsMsg msg = idl::ToWeightsMsg(run_id_, w);
    msg.instance = instance_;
    Status st = writer_.Write(msg);
    for (int tries = 0; !st.ok() && st.code() == ErrorCode::kUnavailable && tries < 10; ++tries) {
      st = writer_.Write(msg);  // a slow reader holds acks back; the newest still matters
    }
    if (!st.ok()) {
      spdlog::warn("policy weights v{} not published: {}", w.version, st.ToString());
      continue;
    }
    std::lock_guard<std::mutex> lock(mu_);
    published_ = w.version;
  }
}

}  // namespace cemrrl::run
