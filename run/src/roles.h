// The learner process's roles and their shared plumbing (private to cemrrl_learner_process).
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cemrrl/idl/endpoints.h"
#include "cemrrl/idl/participant.h"
#include "cemrrl/idl/validate.h"
#include "cemrrl/run/learner_process.h"
#include "cemrrl/run/learner_streams.h"
#include "cemrrl/learner/metrics_csv.h"
#include "episode_assembler.h"

namespace cemrrl::run {

using learner::AcReport;
using learner::ActorCriticLearner;
using learner::IntrinsicLearner;
using learner::MetricsCsv;
using learner::ScoredEpisode;

using StopFn = std::function<bool()>;

// The samples a learner expects (run id, sizes, the actors' fingerprint, stream ids and
// episode length); a StreamRange count of 0 leaves that id unchecked.
idl::ExpectedLayout MakeLayout(const LearnerProcessOptions& options, const StreamRange& streams);

// Streams the episode assembler keeps state for: num_actors x envs_per_actor (the Validator
// refuses other ids first), EpisodeAssembler::kDefaultMaxStreams when the range is unknown,
// never more than 65536.
size_t AssemblerStreams(const StreamRange& streams);

// Status ~1 Hz and a progress line every few seconds for one role.
class RoleReporter {
 public:
  RoleReporter(idl::Writer<idl::StatusMsg> writer, const LearnerProcessOptions& options,
               std::string role);
  // Publishes / logs when their period elapsed (or force); `line` is called for the log.
  // status_now: publish the status now too (rates keep their period), e.g. news the
  // actors' in-flight gates wait for.
  void Tick(const idl::StatusMsg& counters, const std::function<std::string(double)>& line,
            bool force = false, bool status_now = false);
  // The counters' starting point for the rates (restored totals are not this run's work).
  void Rebase(uint64_t steps, uint64_t updates);

 private:
  using Clock = std::chrono::steady_clock;
  idl::Writer<idl::StatusMsg> writer_;
  const LearnerProcessOptions& options_;
  std::string role_;
  Clock::time_point t0_ = Clock::now(), last_status_ = t0_, last_log_ = t0_;
  uint64_t steps_at_status_ = 0, updates_at_status_ = 0;
  float steps_rate_ = 0, updates_rate_ = 0;
};

// Latest-value slot + thread: the training thread offers weights and never waits for the
// 3-33 ms dds_write of a large sample (docs/architecture.md §3); a newer offer replaces an
// unpublished one (counted as superseded).
class WeightsPublisher {
 public:
  WeightsPublisher(idl::Writer<idl::PolicyWeightsMsg> writer, std::string run_id,
                   uint64_t instance);
  ~WeightsPublisher();  // Stop()
  void Offer(nn::PolicyWeights weights);
  // Publishes what is pending, then joins the thread.
  void Stop();
  int64_t published_version() const;
  int64_t superseded() const;

 private:
  void Loop();
  idl::Writer<idl::PolicyWeightsMsg> writer_;
  std::string run_id_;
  uint64_t instance_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::optional<nn::PolicyWeights> pending_;
  bool stopping_ = false;
  int64_t published_ = -1, superseded_ = 0;
  std::thread thread_;
};

// Transitions -> IntrinsicLearner -> scored trajectories.
class IntrinsicRole {
 public:
  static Result<std::unique_ptr<IntrinsicRole>> Create(const idl::Participant& participant,
                                                       const LearnerProcessOptions& options,
                                                       const StreamRange& streams);
  Status Run(const StopFn& stop);
  IntrinsicLearner& learner() { return learner_; }
  bool ActorsWriting() const;  // our transition reader has matched writers
  // After a restore, before Run: status episodes and the budget count from here.
  void StartSession();

 private:
  IntrinsicRole(const LearnerProcessOptions& options, const StreamRange& streams,
                idl::Reader<idl::TransitionMsg> reader, idl::Writer<idl::TrajectoryMsg> writer,
                idl::Writer<idl::StatusMsg> status);
  Status Score(AssembledEpisode* episode, const StopFn& stop);
  void Report(bool force, bool status_now = false);
  // The Validator's drops plus the assembler's refused steps (kOther: a stream over its cap).
  idl::RejectCounters Rejects() const;

  const LearnerProcessOptions& options_;
  IntrinsicLearner learner_;
  idl::Reader<idl::TransitionMsg> reader_;
  idl::Writer<idl::TrajectoryMsg> writer_;
  RoleReporter reporter_;
  idl::Validator validator_;
  EpisodeAssembler assembler_;
  std::vector<idl::TransitionMsg> batch_;
  std::deque<AssembledEpisode> ready_;
  AssembledEpisode scratch_;
  ScoredEpisode scored_;
  idl::TrajectoryMsg out_;
  int64_t received_ = 0, backlog_dropped_ = 0, published_ = 0, newest_version_ = 0;
  double take_s_ = 0, write_s_ = 0;  // seconds blocked in reader Take / trajectory Write
  int64_t episodes_base_ = 0;  // restored episodes (StartSession)
  bool warned_stream_cap_ = false;
};

// Trajectories -> ActorCriticLearner -> policy weights (via WeightsPublisher).
class AcRole {
 public:
  static Result<std::unique_ptr<AcRole>> Create(const idl::Participant& participant,
                                                const LearnerProcessOptions& options,
                                                const StreamRange& streams);
  Status Run(const StopFn& stop);
  ActorCriticLearner& learner() { return learner_; }
  // After a restore, before Run: rates count from the restored counters.
  void StartSession();

 private:
  AcRole(const LearnerProcessOptions& options, const StreamRange& streams,
         idl::Reader<idl::TrajectoryMsg> reader, idl::Writer<idl::PolicyWeightsMsg> weights,
         idl::Writer<idl::StatusMsg> status);
  void Ingest(const idl::TrajectoryMsg& msg);
  void WriteMetrics(const idl::TrajectoryMsg& msg, const AcReport& report, int64_t lag,
                    double ac_seconds);
  void Report(bool force, bool status_now = false);

  const LearnerProcessOptions& options_;
  ActorCriticLearner learner_;
  std::unique_ptr<MetricsCsv> metrics_;  // null: options.metrics_path ""
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  idl::Reader<idl::TrajectoryMsg> reader_;
  WeightsPublisher publisher_;
  RoleReporter reporter_;
  idl::Validator validator_;
  std::vector<idl::TrajectoryMsg> batch_;
  ScoredEpisode episode_;
  int64_t received_ = 0, dropped_ = 0, ingested_ = 0;
  int64_t duplicates_ = 0;  // resent episodes we already held (refused)
  int64_t gaps_refused_ = 0;  // episodes after a missing one of their stream (refused)
  int64_t acked_published_ = 0;  // ingested_ when a status last went out at once
  // What a crash would restart us from until our first periodic checkpoint is written.
  ActorCriticLearner::StreamMarks started_marks_;
  // Version lag at ingestion: our updates minus the version that played the episode.
  int64_t lag_sum_ = 0, lag_max_ = 0;
  double take_s_ = 0;  // seconds blocked in reader Take
  bool ingested_unannounced_ = false;  // an episode ingested without new weights (warm-up)
};

}  // namespace cemrrl::run
