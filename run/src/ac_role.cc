#include <pthread.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "cemrrl/idl/bridge.h"
#include "roles.h"

namespace cemrrl::run {

using learner::AcCounters;
using learner::AcReport;
using learner::ActorCriticLearner;
using learner::EpisodeOrigin;
using learner::EpisodeReport;
using learner::MetricsCsv;
using learner::kRobots;

Result<std::unique_ptr<AcRole>> AcRole::Create(const idl::Participant& p,
                                               const LearnerProcessOptions& o,
                                               const StreamRange& streams) {
  CEMRRL_ASSIGN_OR_RETURN(auto jt, idl::Topic<idl::TrajectoryMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto wt, idl::Topic<idl::PolicyWeightsMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto st, idl::Topic<idl::StatusMsg>::Create(p));
  idl::EndpointOptions rx;
  rx.max_samples = o.trajectory_depth;
  CEMRRL_ASSIGN_OR_RETURN(auto reader, idl::Reader<idl::TrajectoryMsg>::Create(p, jt, o.run_id, rx));
  CEMRRL_ASSIGN_OR_RETURN(auto weights, idl::Writer<idl::PolicyWeightsMsg>::Create(p, wt, o.run_id));
  CEMRRL_ASSIGN_OR_RETURN(auto status, idl::Writer<idl::StatusMsg>::Create(p, st, o.run_id));
  auto role = std::unique_ptr<AcRole>(
      new AcRole(o, streams, std::move(reader), std::move(weights), std::move(status)));
  if (!o.metrics_path.empty()) {
    CEMRRL_ASSIGN_OR_RETURN(role->metrics_, MetricsCsv::Open(o.metrics_path));
  }
  return role;
}

AcRole::AcRole(const LearnerProcessOptions& o, const StreamRange& streams,
               idl::Reader<idl::TrajectoryMsg> r, idl::Writer<idl::PolicyWeightsMsg> w,
               idl::Writer<idl::StatusMsg> s)
    : options_(o),
      learner_(o.train),
      reader_(std::move(r)),
      publisher_(std::move(w), o.run_id, o.instance),
      reporter_(std::move(s), o, "learner-ac"),
      validator_(MakeLayout(o, streams)) {}

void AcRole::Ingest(const idl::TrajectoryMsg& msg) {
  // An actor resends what our acknowledgements (status) did not cover when a learner comes
  // back; what we already hold from that actor process is refused here, once.
  auto& marks = learner_.mutable_stream_marks();
  const auto mark = marks.find({msg.actor_id, msg.env_id});
  if (mark != marks.end() && mark->second.actor_instance == msg.actor_instance) {
    if (msg.episode_id <= mark->second.episode) {
      ++duplicates_;
      return;
    }
    if (options_.resend_window > 0 && msg.episode_id > mark->second.episode + 1) {
      // A gap: an earlier episode of this stream never reached us. Our acknowledgement is the
      // newest episode we hold, so taking this one would acknowledge the missing ones too and
      // the actor would let them go; refused (counted), the actor writes them again.
      ++gaps_refused_;
      return;
    }
  }
  const Status st = idl::FromTrajectoryMsg(msg, &episode_.first, &episode_.steps);
  if (!st.ok()) {
    ++dropped_;
    spdlog::warn("dropped trajectory: {}", st.message());
    return;
  }
  episode_.beta = msg.beta;
  episode_.intrinsic_updates = static_cast<int64_t>(msg.intrinsic_version);
  double sum = 0.0;
  for (float r : msg.r_int) sum += r;
  episode_.mean_r_int = sum / static_cast<double>(msg.r_int.size());
  const int64_t lag = learner_.updates() - episode_.first.policy_version;
  lag_sum_ += lag;
  lag_max_ = std::max(lag_max_, lag);
  const auto t0 = std::chrono::steady_clock::now();
  const AcReport report = learner_.IngestEpisode(episode_);
  ++ingested_;
  marks[{msg.actor_id, msg.env_id}] = {msg.actor_instance, msg.episode_id};
  // New weights leave the training thread at once (WeightsPublisher's own thread).
  // Without new weights (warm-up) only our status tells the actors' in-flight gates that
  // the episode arrived: publish it now, not at the next ~1 Hz tick.
  if (report.updates > 0 && learner_.health().ok()) {
    publisher_.Offer(learner_.Weights());
  } else {
    ingested_unannounced_ = true;
  }
  if (metrics_) {
    WriteMetrics(msg, report, lag,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
}

// The in-process row's learner side: nav_time, afe, the collision bits and env_seconds are
// the actor's (the launcher joins its EpisodeStats by stream and episode id).
void AcRole::WriteMetrics(const idl::TrajectoryMsg& msg, const AcReport& report, int64_t lag,
                          double ac_seconds) {
  EpisodeReport r;
  r.episode = learner_.counters().episodes - 1;  // restored ones included: a resume continues
  r.steps = static_cast<int>(msg.steps.size());
  switch (msg.steps.back().outcome) {
    case idl::Outcome::kSuccess: r.outcome = sim::Outcome::kSuccess; break;
    case idl::Outcome::kCollision: r.outcome = sim::Outcome::kCollision; break;
    case idl::Outcome::kTimeout: r.outcome = sim::Outcome::kTimeout; break;
    default: r.outcome = sim::Outcome::kRunning; break;
  }
  for (const idl::StepMsg& step : msg.steps) {
    for (int i = 0; i < kRobots && i < static_cast<int>(step.reward_ext.size()); ++i) {
      r.ext_return[i] += step.reward_ext[i];
    }
  }
  for (int i = 0; i < kRobots; ++i) {
    r.ext_return_sum += r.ext_return[i];
  }
  r.alpha = learner_.ReportedAlpha(episode_.first.policy_version);
  r.mean_r_int = episode_.mean_r_int;
  r.mean_novelty = msg.novelty;
  r.mean_bonus = msg.bonus;
  r.mean_entropy = msg.entropy_term;
  r.policy_version = episode_.first.policy_version;
  r.ac_updates = learner_.updates();
  r.intrinsic_updates = episode_.intrinsic_updates;
  r.ac = report;
  r.intrinsic.rnd_loss = msg.rnd_loss;
  r.intrinsic.inverse_loss = msg.inverse_loss;
  r.intrinsic.beta_loss = msg.beta_loss;
  r.intrinsic.beta = msg.beta;
  r.beta = msg.beta;
  r.fast_lr = options_.train.fast.LearningRate(learner_.updates());
  r.score_seconds = msg.score_seconds;
  r.intrinsic_update_seconds = msg.update_seconds;
  r.ac_seconds = ac_seconds;
  EpisodeOrigin o;
  o.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  o.actor = msg.actor_id;
  o.env = msg.env_id;
  o.actor_episode = msg.episode_id;
  o.version_lag = lag;
  metrics_->Append(r, o);
}

void AcRole::Report(bool force, bool status_now) {
  const AcCounters& c = learner_.counters();
  idl::StatusMsg s;
  s.steps = static_cast<uint64_t>(c.transitions);
  s.updates = static_cast<uint64_t>(learner_.updates());
  s.policy_version = static_cast<uint64_t>(learner_.updates());
  s.rejects = validator_.counters();
  s.episodes = static_cast<uint64_t>(ingested_);
  s.dropped_episodes = static_cast<uint64_t>(dropped_);
  s.wait_s = static_cast<float>(take_s_);  // no output to block on: weights go out on
                                           // the publisher's own thread
  std::optional<ActorCriticLearner::StreamMarks> written;
  if (options_.checkpointed_marks) written = options_.checkpointed_marks();
  const ActorCriticLearner::StreamMarks& durable = written ? *written : started_marks_;
  for (const auto& [stream, mark] : learner_.stream_marks()) {
    uint64_t checkpointed = mark.episode + 1;  // no periodic checkpoints: what we hold
    if (options_.checkpointed_marks) {
      const auto d = durable.find(stream);
      checkpointed = d != durable.end() && d->second.actor_instance == mark.actor_instance
                         ? d->second.episode + 1
                         : 0;
    }
    s.acked.insert(s.acked.end(),
                   {stream.first, stream.second, mark.actor_instance, mark.episode, checkpointed});
  }
  reporter_.Tick(s, [&](double elapsed) {
    const double ratio = received_ > 0 ? static_cast<double>(learner_.updates()) / received_ : 0;
    return fmt::format(
        "actor-critic: {} episodes received ({:.2f}/s), {} ingested, {} dropped, {} duplicates "
        "refused, {} refused after a gap, {} updates "
        "({:.3f} per received episode), published v{} ({} superseded), policy lag mean {:.1f} "
        "max {}, {} rejected, update {:.2f}s, waited {:.2f}s in Take",
        received_, received_ / std::max(elapsed, 1e-9), ingested_, dropped_, duplicates_,
        gaps_refused_, learner_.updates(),
        ratio, publisher_.published_version(), publisher_.superseded(),
        ingested_ > 0 ? static_cast<double>(lag_sum_) / ingested_ : 0.0, lag_max_,
        validator_.counters().total(), c.update_seconds, take_s_);
  }, force, status_now);
}

void AcRole::StartSession() {
  reporter_.Rebase(static_cast<uint64_t>(learner_.counters().transitions),
                   static_cast<uint64_t>(learner_.updates()));
}

Status AcRole::Run(const StopFn& stop) {
  started_marks_ = learner_.stream_marks();  // restored by --resume, or none
  publisher_.Offer(learner_.Weights());  // version 0: actors start from the learner's nets
  Report(false, true);  // the launcher starts the next process once our first status is in
  const size_t take_max = options_.throughput ? 256 : 1;
  pthread_setname_np(pthread_self(), "actor-critic");  // per-thread CPU in bench / top -H
  while (!stop() && !(options_.episodes > 0 && ingested_ >= options_.episodes)) {
    const auto t0 = std::chrono::steady_clock::now();
    CEMRRL_ASSIGN_OR_RETURN(size_t n, reader_.Take(&batch_, take_max, std::chrono::milliseconds(100)));
    take_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (n > 0) validator_.DropInvalid(&batch_);
    received_ += static_cast<int64_t>(batch_.size());
    // Throughput mode: only the newest `backlog_episodes` of a burst are learned from.
    size_t first = 0;
    if (options_.throughput && batch_.size() > options_.backlog_episodes) {
      first = batch_.size() - options_.backlog_episodes;
      dropped_ += static_cast<int64_t>(first);
    }
    for (size_t i = first; i < batch_.size() && learner_.health().ok(); ++i) Ingest(batch_[i]);
    if (!learner_.health().ok()) {
      // Diverged: the actors keep the last finite weights, no checkpoint is written.
      publisher_.Stop();
      Report(true);
      return learner_.health();
    }
    if (metrics_ && !metrics_->status().ok()) {
      // Its record would be lost from here on (a full disk): stop, the launcher says why.
      publisher_.Stop();
      Report(true);
      return metrics_->status();
    }
    // Acknowledgements free the actors' resend windows: a quarter window ingested (per
    // actor stream, at most) since our last status is news that cannot wait for the tick.
    const int64_t ack_every = std::max(1, options_.resend_window / 4);
    const bool acks_due = options_.resend_window > 0 && ingested_ - acked_published_ >= ack_every;
    if (ingested_unannounced_ || acks_due) acked_published_ = ingested_;
    Report(false, ingested_unannounced_ || acks_due);
    ingested_unannounced_ = false;
    if (options_.at_safe_point) options_.at_safe_point(&learner_, nullptr);
  }
  publisher_.Stop();  // the last weights go out before we return
  Report(true);
  return OkStatus();
}

}  // namespace cemrrl::run
