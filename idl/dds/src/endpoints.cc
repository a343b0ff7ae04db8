// Topic<T>, Writer<T>, Reader<T>: entity creation with the §3 QoS, explicit instantiation
// for the five message types. Sample (de)serialisation lives in convert.cc.
#include "cemrrl/idl/endpoints.h"

#include <dds/dds.h>

#include <atomic>
#include <mutex>
#include <thread>
#include <type_traits>

#include "cemrrl/base/check.h"

#include "convert.h"
#include "qos.h"

namespace cemrrl::idl {
namespace {

using Clock = std::chrono::steady_clock;

// Cyclone 0.10.2 has only a process-wide switch for write batching
// (dds_write_set_batch). Once a batching writer exists, every other writer flushes after
// each write, so only batching writers ever hold samples back.
std::atomic<bool> g_batching_on{false};

void EnableBatching() {
  static std::once_flag once;
  std::call_once(once, [] {
    g_batching_on = true;
    dds_write_set_batch(true);
  });
}

// DDS partitions are glob patterns: a run id must be a plain name.
Status CheckRunId(const std::string& run_id) {
  if (run_id.empty()) return InvalidArgument("run id is empty (it is the DDS partition)");
  if (run_id.find_first_of("*?[]\\") != std::string::npos) {
    return InvalidArgument("run id '" + run_id + "': contains a partition wildcard (*?[]\\)");
  }
  return OkStatus();
}

// Polls a matched count until it reaches n; matching is asynchronous in DDS.
template <typename CountFn>
Status WaitForCount(CountFn count_fn, int n, std::chrono::milliseconds timeout,
                    const char* what, const char* topic) {
  const Clock::time_point deadline = Clock::now() + timeout;
  while (true) {
    CEMRRL_ASSIGN_OR_RETURN(int count, count_fn());
    if (count >= n) return OkStatus();
    if (Clock::now() >= deadline) {
      return Unavailable(std::string(topic) + ": " + std::to_string(count) + " " + what +
                         " matched, wanted " + std::to_string(n) + " within " +
                         std::to_string(timeout.count()) + " ms");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

}  // namespace

template <typename T>
Result<Topic<T>> Topic<T>::Create(const Participant& participant) {
  constexpr TopicKind kind = TopicTraits<T>::kKind;
  detail::QosPtr qos = detail::EndpointQos(kind, EndpointOptions{});
  const dds_entity_t topic = dds_create_topic(participant.handle(), detail::Descriptor(kind),
                                              TopicTraits<T>::kName, qos.get(), nullptr);
  CEMRRL_RETURN_IF_ERROR(
      detail::FromDds(topic, std::string("dds_create_topic ") + TopicTraits<T>::kName));
  Topic result;
  result.topic_ = detail::Entity(topic);
  return result;
}

template <typename T>
Result<Writer<T>> Writer<T>::Create(const Participant& participant, const Topic<T>& topic,
                                    const std::string& run_id, const EndpointOptions& options) {
  CEMRRL_RETURN_IF_ERROR(CheckRunId(run_id));
  const std::string where = std::string(" for ") + TopicTraits<T>::kName + " run " + run_id;
  Writer result;
  const dds_entity_t pub = dds_create_publisher(
      participant.handle(), detail::PartitionQos(run_id).get(), nullptr);
  CEMRRL_RETURN_IF_ERROR(detail::FromDds(pub, "dds_create_publisher" + where));
  result.publisher_ = detail::Entity(pub);
  // Cyclone 0.10.2 reads the batching switch when a writer is created: switched on after
  // dds_create_writer, a "batching" writer still sent one datagram per write (measured:
  // as many sendmsg calls as samples).
  result.batch_ = options.batch_writes;
  if (result.batch_) EnableBatching();
  detail::QosPtr qos = detail::EndpointQos(TopicTraits<T>::kKind, options);
  const dds_entity_t wr = dds_create_writer(pub, topic.handle(), qos.get(), nullptr);
  CEMRRL_RETURN_IF_ERROR(detail::FromDds(wr, "dds_create_writer" + where));
  result.writer_ = detail::Entity(wr);
  result.instances_ = std::make_unique<detail::InstanceCache>();
  return result;
}

template <typename T>
Writer<T>::Writer(Writer&&) noexcept = default;
template <typename T>
Writer<T>& Writer<T>::operator=(Writer&&) noexcept = default;
template <typename T>
Writer<T>::~Writer() = default;

template <typename T>
Status Writer<T>::Write(const T& msg) {
  Status status;
  if constexpr (std::is_same_v<T, TransitionMsg>) {
    status = detail::WriteSample(writer_.get(), instances_.get(), msg);
  } else {
    status = detail::WriteSample(writer_.get(), msg);
  }
  if (!batch_ && g_batching_on.load(std::memory_order_relaxed)) dds_write_flush(writer_.get());
  return status;
}

template <typename T>
void Writer<T>::Flush() {
  if (batch_) dds_write_flush(writer_.get());
}

template <typename T>
Status Writer<T>::WaitForAcks(std::chrono::milliseconds timeout) const {
  const dds_return_t rc = dds_wait_for_acks(writer_.get(), DDS_MSECS(timeout.count()));
  if (rc == DDS_RETCODE_TIMEOUT) {
    return Unavailable(std::string("unacknowledged samples on ") + TopicTraits<T>::kName);
  }
  return detail::FromDds(rc, std::string("wait for acks on ") + TopicTraits<T>::kName);
}

namespace {

Result<dds_publication_matched_status_t> PublicationMatched(dds_entity_t writer,
                                                            const char* topic) {
  dds_publication_matched_status_t status;
  CEMRRL_RETURN_IF_ERROR(detail::FromDds(dds_get_publication_matched_status(writer, &status),
                                         std::string("publication matched status of ") + topic));
  return status;
}

}  // namespace

template <typename T>
Result<int> Writer<T>::MatchedReaders() const {
  CEMRRL_ASSIGN_OR_RETURN(auto status, PublicationMatched(writer_.get(), TopicTraits<T>::kName));
  return static_cast<int>(status.current_count);
}

template <typename T>
Result<uint64_t> Writer<T>::ReadersEverMatched() const {
  CEMRRL_ASSIGN_OR_RETURN(auto status, PublicationMatched(writer_.get(), TopicTraits<T>::kName));
  return static_cast<uint64_t>(status.total_count);
}

template <typename T>
Status Writer<T>::WaitForReaders(int n, std::chrono::milliseconds timeout) const {
  return WaitForCount([this] { return MatchedReaders(); }, n, timeout, "readers",
                      TopicTraits<T>::kName);
}

template <typename T>
Result<bool> Writer<T>::MatchedReaderOf(const std::string& participant_guid) const {
  const std::string what = std::string("matched readers of ") + TopicTraits<T>::kName;
  // Sized by a first call (readers may come and go between the two: the second is capped).
  const dds_return_t count = dds_get_matched_subscriptions(writer_.get(), nullptr, 0);
  CEMRRL_RETURN_IF_ERROR(detail::FromDds(count, what));
  std::vector<dds_instance_handle_t> handles(static_cast<size_t>(count) + 8);
  const dds_return_t n = dds_get_matched_subscriptions(writer_.get(), handles.data(), handles.size());
  CEMRRL_RETURN_IF_ERROR(detail::FromDds(n, what));
  for (dds_return_t k = 0; k < std::min<dds_return_t>(n, static_cast<dds_return_t>(handles.size()));
       ++k) {
    dds_builtintopic_endpoint_t* reader = dds_get_matched_subscription_data(writer_.get(), handles[k]);
    if (reader == nullptr) continue;  // unmatched meanwhile
    const bool theirs = detail::GuidHex(reader->participant_key.v) == participant_guid;
    dds_builtintopic_free_endpoint(reader);
    if (theirs) return true;
  }
  return false;
}

template <typename T>
Result<Reader<T>> Reader<T>::Create(const Participant& participant, const Topic<T>& topic,
                                    const std::string& run_id, const EndpointOptions& options) {
  CEMRRL_RETURN_IF_ERROR(CheckRunId(run_id));
  const std::string where = std::string(" for ") + TopicTraits<T>::kName + " run " + run_id;
  Reader result;
  const dds_entity_t sub = dds_create_subscriber(
      participant.handle(), detail::PartitionQos(run_id).get(), nullptr);
  CEMRRL_RETURN_IF_ERROR(detail::FromDds(sub, "dds_create_subscriber" + where));
  result.subscriber_ = detail::Entity(sub);
  detail::QosPtr qos = detail::EndpointQos(TopicTraits<T>::kKind, options);
  const dds_entity_t rd = dds_create_reader(sub, topic.handle(), qos.get(), nullptr);
  CEMRRL_RETURN_IF_ERROR(detail::FromDds(rd, "dds_create_reader" + where));
  result.reader_ = detail::Entity(rd);
  result.cache_ = std::make_unique<detail::TakeCache>(TopicTraits<T>::kKind);
  result.coalesce_ = options.coalesce;
  // The read condition is a child of the reader; the wait-set only references it.
  const dds_entity_t cond = dds_create_readcondition(rd, DDS_ANY_STATE);
  CEMRRL_RETURN_IF_ERROR(detail::FromDds(cond, "dds_create_readcondition" + where));
  const dds_entity_t ws = dds_create_waitset(participant.handle());
  CEMRRL_RETURN_IF_ERROR(detail::FromDds(ws, "dds_create_waitset" + where));
  result.waitset_ = detail::Entity(ws);
  CEMRRL_RETURN_IF_ERROR(
      detail::FromDds(dds_waitset_attach(ws, cond, rd), "dds_waitset_attach" + where));
  return result;
}

template <typename T>
Reader<T>::Reader(Reader&&) noexcept = default;
template <typename T>
Reader<T>& Reader<T>::operator=(Reader&&) noexcept = default;
template <typename T>
Reader<T>::~Reader() = default;

template <typename T>
Result<size_t> Reader<T>::Take(std::vector<T>* out, size_t max,
                               std::chrono::milliseconds timeout) {
  CEMRRL_CHECK(out != nullptr && max >= 1);
  const Clock::time_point deadline = Clock::now() + timeout;
  while (true) {
    CEMRRL_ASSIGN_OR_RETURN(size_t n, detail::TakeSamples(reader_.get(), cache_.get(), max, out));
    const Clock::duration left = deadline - Clock::now();
    if (n > 0 || left <= Clock::duration::zero()) return n;
    const dds_return_t rc = dds_waitset_wait(
        waitset_.get(), nullptr, 0,
        std::chrono::duration_cast<std::chrono::nanoseconds>(left).count());
    CEMRRL_RETURN_IF_ERROR(
        detail::FromDds(rc, std::string("dds_waitset_wait on ") + TopicTraits<T>::kName));
    if (rc == 0) {  // timed out: one last non-blocking take for a sample that just came
      CEMRRL_ASSIGN_OR_RETURN(size_t late, detail::TakeSamples(reader_.get(), cache_.get(), max, out));
      return late;
    }
    if (coalesce_.count() > 0) {
      std::this_thread::sleep_for(std::min<Clock::duration>(coalesce_, deadline - Clock::now()));
    }
  }
}

template <typename T>
Result<int> Reader<T>::MatchedWriters() const {
  dds_subscription_matched_status_t status;
  CEMRRL_RETURN_IF_ERROR(
      detail::FromDds(dds_get_subscription_matched_status(reader_.get(), &status),
                      std::string("subscription matched status of ") + TopicTraits<T>::kName));
  return static_cast<int>(status.current_count);
}

template <typename T>
Status Reader<T>::WaitForWriters(int n, std::chrono::milliseconds timeout) const {
  return WaitForCount([this] { return MatchedWriters(); }, n, timeout, "writers",
                      TopicTraits<T>::kName);
}

#define CEMRRL_INSTANTIATE_ENDPOINTS(M) \
  template class Topic<M>;              \
  template class Writer<M>;             \
  template class Reader<M>;
CEMRRL_INSTANTIATE_ENDPOINTS(TransitionMsg)
CEMRRL_INSTANTIATE_ENDPOINTS(TrajectoryMsg)
CEMRRL_INSTANTIATE_ENDPOINTS(PolicyWeightsMsg)
CEMRRL_INSTANTIATE_ENDPOINTS(EpisodeStatsMsg)
CEMRRL_INSTANTIATE_ENDPOINTS(StatusMsg)
#undef CEMRRL_INSTANTIATE_ENDPOINTS

}  // namespace cemrrl::idl
