#include <pthread.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "cemrrl/idl/bridge.h"
#include "roles.h"

namespace cemrrl::run {

using learner::IntrinsicCounters;
namespace {
constexpr size_t kFaithfulTake = 64;  // small takes: a busy learner leaves the rest queued
constexpr std::chrono::milliseconds kThroughputSlice{20};
using Clock = std::chrono::steady_clock;
double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }
}

Result<std::unique_ptr<IntrinsicRole>> IntrinsicRole::Create(const idl::Participant& p,
                                                             const LearnerProcessOptions& o,
                                                             const StreamRange& streams) {
  CEMRRL_ASSIGN_OR_RETURN(auto tt, idl::Topic<idl::TransitionMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto jt, idl::Topic<idl::TrajectoryMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto st, idl::Topic<idl::StatusMsg>::Create(p));
  idl::EndpointOptions rx;
  rx.max_samples = o.transition_depth;  // the faithful back-pressure window
  rx.coalesce = std::chrono::microseconds(500);
  CEMRRL_ASSIGN_OR_RETURN(auto reader, idl::Reader<idl::TransitionMsg>::Create(p, tt, o.run_id, rx));
  idl::EndpointOptions tx;
  tx.max_samples = o.trajectory_depth;
  CEMRRL_ASSIGN_OR_RETURN(auto writer, idl::Writer<idl::TrajectoryMsg>::Create(p, jt, o.run_id, tx));
  CEMRRL_ASSIGN_OR_RETURN(auto status, idl::Writer<idl::StatusMsg>::Create(p, st, o.run_id));
  return std::unique_ptr<IntrinsicRole>(
      new IntrinsicRole(o, streams, std::move(reader), std::move(writer), std::move(status)));
}

IntrinsicRole::IntrinsicRole(const LearnerProcessOptions& o, const StreamRange& streams,
                             idl::Reader<idl::TransitionMsg> r, idl::Writer<idl::TrajectoryMsg> w,
                             idl::Writer<idl::StatusMsg> s)
    : options_(o),
      learner_(o.train),
      reader_(std::move(r)),
      writer_(std::move(w)),
      reporter_(std::move(s), o, "learner-intrinsic"),
      validator_(MakeLayout(o, streams)),
      assembler_(AssemblerStreams(streams)) {}

idl::RejectCounters IntrinsicRole::Rejects() const {
  idl::RejectCounters r = validator_.counters();
  r.by_cause[static_cast<size_t>(idl::RejectCause::kOther)] +=
      static_cast<uint64_t>(assembler_.counters().refused_steps);
  return r;
}

// Feeds one whole episode, in step order, to the IntrinsicLearner and publishes the result.
Status IntrinsicRole::Score(AssembledEpisode* ep, const StopFn& stop) {
  bool finished = false;
  const IntrinsicCounters before = learner_.counters();
  for (size_t t = 0; t < ep->steps.size(); ++t) {
    newest_version_ = std::max(newest_version_, ep->infos[t].policy_version);
    finished = learner_.Ingest(ep->infos[t], ep->steps[t], &scored_);
  }
  if (!finished) return Internal("intrinsic learner did not finish an assembled episode");
  idl::ToTrajectoryMsg(options_.run_id, scored_.first, scored_.steps, scored_.beta,
                       static_cast<uint64_t>(scored_.intrinsic_updates), &out_);
  out_.actor_instance = ep->actor_instance;
  // The figures only this learner knows, for the actor-critic learner's per-episode metrics.
  const IntrinsicCounters& after = learner_.counters();
  out_.novelty = scored_.mean_novelty;
  out_.bonus = scored_.mean_bonus;
  out_.entropy_term = scored_.mean_entropy;
  out_.rnd_loss = after.last.rnd_loss;
  out_.inverse_loss = after.last.inverse_loss;
  out_.beta_loss = after.last.beta_loss;
  out_.score_seconds = after.score_seconds - before.score_seconds;
  out_.update_seconds = after.update_seconds - before.update_seconds;
  // Reliable keep-all: a full actor-critic reader blocks us, and so, upstream, the actors.
  const Clock::time_point w0 = Clock::now();
  Status st = writer_.Write(out_);
  while (!st.ok() && st.code() == ErrorCode::kUnavailable && !stop()) st = writer_.Write(out_);
  write_s_ += Seconds(Clock::now() - w0);
  if (st.ok()) ++published_;
  return st.ok() || stop() ? OkStatus() : st;
}

void IntrinsicRole::Report(bool force, bool status_now) {
  const IntrinsicCounters& c = learner_.counters();
  const AssemblerCounters& a = assembler_.counters();
  idl::StatusMsg s;
  s.steps = static_cast<uint64_t>(c.steps);
  s.updates = static_cast<uint64_t>(c.updates);
  s.policy_version = static_cast<uint64_t>(newest_version_);
  s.rejects = Rejects();
  s.episodes = static_cast<uint64_t>(c.episodes - episodes_base_);  // this process's
  s.dropped_episodes = static_cast<uint64_t>(a.dropped_episodes + backlog_dropped_);
  s.wait_s = static_cast<float>(take_s_);
  s.blocked_s = static_cast<float>(write_s_);  // the actor-critic learner's reader was full
  reporter_.Tick(s, [&](double elapsed) {
    const double ratio = received_ > 0 ? static_cast<double>(c.updates) / received_ : 0.0;
    return fmt::format(
        "intrinsic: {} steps received ({:.0f}/s), {} ingested, {} updates ({:.3f} per received "
        "step), {} episodes scored, dropped {} (order) + {} (backlog), {} restarted by a resend, "
        "{} rejected, score {:.2f}s "
        "update {:.2f}s, waited {:.2f}s in Take, {:.2f}s in trajectory Write",
        received_, received_ / std::max(elapsed, 1e-9), c.steps, c.updates, ratio, c.episodes,
        a.dropped_episodes, backlog_dropped_, a.resent_restarts, s.rejects.total(), c.score_seconds,
        c.update_seconds, take_s_, write_s_);
  }, force, status_now);
}

Status IntrinsicRole::Run(const StopFn& stop) {
  const bool throughput = options_.throughput;
  const size_t take_max = throughput ? 4096 : kFaithfulTake;
  Report(false, true);  // the launcher starts the next process once our first status is in
  pthread_setname_np(pthread_self(), "intrinsic");  // per-thread CPU in bench / top -H
  while (!stop() && !(options_.episodes > 0 &&
                       learner_.counters().episodes - episodes_base_ >= options_.episodes)) {
    const auto timeout = std::chrono::milliseconds(ready_.empty() ? 100 : 0);
    const Clock::time_point t0 = Clock::now();
    CEMRRL_ASSIGN_OR_RETURN(size_t n, reader_.Take(&batch_, take_max, timeout));
    take_s_ += Seconds(Clock::now() - t0);
    if (n > 0) validator_.DropInvalid(&batch_);
    for (const idl::TransitionMsg& msg : batch_) {
      ++received_;
      if (assembler_.Add(msg, &scratch_)) ready_.push_back(std::move(scratch_));
    }
    if (!warned_stream_cap_ && assembler_.counters().refused_steps > 0) {
      warned_stream_cap_ = true;
      spdlog::warn("dropping received sample (other): a new (actor_id, env_id) stream beyond "
                   "the {} the learner keeps state for (further ones are only counted)",
                   assembler_.max_streams());
    }
    // Throughput mode keeps up by dropping the oldest whole episodes beyond the backlog.
    while (throughput && ready_.size() > options_.backlog_episodes) {
      ready_.pop_front();
      ++backlog_dropped_;
    }
    // Faithful: score everything ready before taking more. Throughput: score for at most
    // kThroughputSlice, then take again (the backlog rule above drops the excess).
    const auto slice_end = std::chrono::steady_clock::now() + kThroughputSlice;
    while (!ready_.empty() && (!throughput || std::chrono::steady_clock::now() < slice_end)) {
      scratch_ = std::move(ready_.front());
      ready_.pop_front();
      CEMRRL_RETURN_IF_ERROR(Score(&scratch_, stop));
      // After every scored episode, not only once the backlog is empty: a backlog drains
      // at the actor-critic learner's pace (our writes block on it), and a checkpoint it
      // captured meanwhile waits here for our part (a kill then rolls back more).
      if (options_.at_safe_point) options_.at_safe_point(nullptr, &learner_);
    }
    Report(false);
    if (options_.at_safe_point) options_.at_safe_point(nullptr, &learner_);
  }
  // The reader stays until the process ends: deleting a full keep-all reader while actors
  // still write waits on Cyclone's receive thread, which holds the reader while it retries
  // the delivery (cmd_learner's exit watchdog covers the same wait in the teardown).
  Report(true);
  return OkStatus();
}

bool IntrinsicRole::ActorsWriting() const {
  Result<int> writers = reader_.MatchedWriters();
  return writers.ok() && *writers > 0;
}

// Resume (cmd_learner --resume): the learner was restored before Run.
void IntrinsicRole::StartSession() {
  const IntrinsicCounters& c = learner_.counters();
  episodes_base_ = c.episodes;
  reporter_.Rebase(static_cast<uint64_t>(c.steps), static_cast<uint64_t>(c.updates));
}

}  // namespace cemrrl::run
