#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>

#include "cemrrl/nn/policy.h"
#include "roles.h"

namespace cemrrl::run {

using learner::kRobots;

size_t AssemblerStreams(const StreamRange& r) {
  constexpr uint64_t kCeiling = 1 << 16;
  if (r.num_actors == 0 || r.envs_per_actor == 0) return EpisodeAssembler::kDefaultMaxStreams;
  const uint64_t n = static_cast<uint64_t>(r.num_actors) * r.envs_per_actor;
  return static_cast<size_t>(std::min(n, kCeiling));
}

idl::ExpectedLayout MakeLayout(const LearnerProcessOptions& o, const StreamRange& streams) {
  idl::ExpectedLayout layout;
  layout.num_actors = streams.num_actors;
  layout.envs_per_actor = streams.envs_per_actor;
  layout.max_steps = static_cast<uint32_t>(std::max(0, o.train.world.max_steps));
  layout.run_id = o.run_id;
  layout.num_robots = kRobots;
  layout.obs_dim = static_cast<uint32_t>(o.train.dims.obs_dim);
  layout.joint_obs_dim = static_cast<uint32_t>(o.train.dims.joint_dim);
  layout.action_dim = nn::kActionDim;
  const nn::Policy probe(o.train.actor, 0);  // layout only
  layout.architectures = {probe.fingerprint()};
  layout.param_counts.assign(kRobots, probe.values().size());
  return layout;
}

RoleReporter::RoleReporter(idl::Writer<idl::StatusMsg> writer, const LearnerProcessOptions& o,
                           std::string role)
    : writer_(std::move(writer)), options_(o), role_(std::move(role)) {}

void RoleReporter::Rebase(uint64_t steps, uint64_t updates) {
  steps_at_status_ = steps;
  updates_at_status_ = updates;
}

void RoleReporter::Tick(const idl::StatusMsg& c, const std::function<std::string(double)>& line,
                        bool force, bool status_now) {
  const Clock::time_point now = Clock::now();
  const double since_status = std::chrono::duration<double>(now - last_status_).count();
  // Every 0.1 s in the first 2 s: the launcher's staggered start and the actors' first
  // in-flight gates wait for a status, and one written before discovery matched is lost.
  const bool starting = std::chrono::duration<double>(now - t0_).count() < 2.0;
  const double status_period =
      starting ? std::min(0.1, options_.status_period_s) : options_.status_period_s;
  const bool period = force || since_status >= status_period;
  if (period) {
    // Rates over the last status period.
    const double dt = std::max(1e-9, since_status);
    steps_rate_ = static_cast<float>((c.steps - steps_at_status_) / dt);
    updates_rate_ = static_cast<float>((c.updates - updates_at_status_) / dt);
    steps_at_status_ = c.steps;
    updates_at_status_ = c.updates;
    last_status_ = now;
  }
  if (period || status_now) {
    idl::StatusMsg s = c;
    s.run_id = options_.run_id;
    s.process_id = role_;
    s.role = role_;
    s.pid = static_cast<uint32_t>(getpid());
    s.instance = options_.instance;
    s.steps_per_s = steps_rate_;
    s.updates_per_s = updates_rate_;
    (void)writer_.Write(s);  // keep-last 1: never blocks
  }
  if (force || std::chrono::duration<double>(now - last_log_).count() >= options_.log_period_s) {
    last_log_ = now;
    spdlog::info("{}", line(std::chrono::duration<double>(now - t0_).count()));
  }
}

}  // namespace cemrrl::run
