// Writer<T> and Reader<T> for the CEMRRL topics. The run id is the DDS partition of the
// endpoint's publisher / subscriber, so two runs on one domain never see each other.
// T is one of the messages of messages.h (explicitly instantiated in src/endpoints.cc).
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/entity.h"
#include "cemrrl/idl/topic.h"

namespace cemrrl::idl {
namespace detail {
struct TakeCache;      // reusable C samples of one reader (src/convert.h)
struct InstanceCache;  // instances a writer registered (src/convert.h)
}

// Move-only. One thread at a time per Writer (Cyclone itself is thread-safe).
template <typename T>
class Writer {
 public:
  // Errors: kInvalidArgument for an empty run id or inconsistent options.
  static Result<Writer> Create(const Participant& participant, const Topic<T>& topic,
                               const std::string& run_id, const EndpointOptions& options = {});
  Writer(Writer&&) noexcept;
  Writer& operator=(Writer&&) noexcept;
  ~Writer();

  // Publishes msg. On a reliable keep-all topic whose reader is full this blocks up to
  // options.max_blocking (back-pressure, docs/architecture.md §5), then returns kUnavailable;
  // nothing is dropped silently. A 1-3 MB PolicyWeights write may block milliseconds:
  // call it off the training thread.
  Status Write(const T& msg);

  // Sends what batch_writes buffered (no-op otherwise); call after each burst, e.g.
  // once per vectorised env step, and before waiting for anything.
  void Flush();

  // Waits until every matched reader acknowledged every sample written so far (reliable
  // topics: the readers hold them); kUnavailable on timeout. Flush() first when batching.
  Status WaitForAcks(std::chrono::milliseconds timeout) const;

  // Number of readers currently matched (same topic and partition).
  Result<int> MatchedReaders() const;
  // Readers matched since the writer was made (cumulative: a reader that left and one that
  // came back count twice).
  Result<uint64_t> ReadersEverMatched() const;
  // Waits until at least n readers matched; kUnavailable on timeout.
  Status WaitForReaders(int n, std::chrono::milliseconds timeout) const;
  // Whether a matched reader belongs to the participant with this GUID (Participant::Guid).
  Result<bool> MatchedReaderOf(const std::string& participant_guid) const;

 private:
  Writer() = default;
  detail::Entity publisher_;
  detail::Entity writer_;  // deleted before the publisher
  std::unique_ptr<detail::InstanceCache> instances_;
  bool batch_ = false;
};

// Move-only. One thread at a time per Reader.
template <typename T>
class Reader {
 public:
  static Result<Reader> Create(const Participant& participant, const Topic<T>& topic,
                               const std::string& run_id, const EndpointOptions& options = {});
  Reader(Reader&&) noexcept;
  Reader& operator=(Reader&&) noexcept;
  ~Reader();

  // Waits up to `timeout` for data, then takes up to `max` samples (max >= 1) in arrival
  // order into *out; out->size() becomes the count, which is 0 on timeout. Elements
  // already in *out are overwritten in place, reusing their buffers. Samples are not
  // validated here: pass the batch to Validator::DropInvalid (validate.h).
  Result<size_t> Take(std::vector<T>* out, size_t max, std::chrono::milliseconds timeout);

  Result<int> MatchedWriters() const;
  // Waits until at least n writers matched; kUnavailable on timeout.
  Status WaitForWriters(int n, std::chrono::milliseconds timeout) const;

 private:
  Reader() = default;
  detail::Entity subscriber_;
  detail::Entity reader_;
  detail::Entity waitset_;  // deleted before the reader
  std::unique_ptr<detail::TakeCache> cache_;
  std::chrono::microseconds coalesce_{0};
};

}  // namespace cemrrl::idl
