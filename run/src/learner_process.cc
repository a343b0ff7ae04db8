#include "cemrrl/run/learner_process.h"

#include <spdlog/spdlog.h>

#include <optional>
#include <random>
#include <string>
#include <thread>

#include "cemrrl/idl/run_guard.h"
#include "roles.h"

namespace cemrrl::run {

Result<LearnerRole> ParseLearnerRole(std::string_view text) {
  if (text == "intrinsic") return LearnerRole::kIntrinsic;
  if (text == "actor-critic") return LearnerRole::kActorCritic;
  if (text == "both") return LearnerRole::kBoth;
  return InvalidArgument("--role '" + std::string(text) +
                         "': expected intrinsic, actor-critic or both");
}

namespace {

std::string StreamsText(const StreamRange& r) {
  if (r.num_actors == 0 || r.envs_per_actor == 0) {
    return fmt::format("stream ids unchecked (at most {} streams)",
                       EpisodeAssembler::kDefaultMaxStreams);
  }
  return fmt::format("actor ids 0..{} x env ids 0..{}", r.num_actors - 1, r.envs_per_actor - 1);
}

// streams {0, 0}: ids unchecked (the overload without a range).
uint64_t NewInstance() {
  std::random_device rd;
  uint64_t v = 0;
  while (v == 0) v = (static_cast<uint64_t>(rd()) << 32) ^ rd();
  return v;
}

// Refuses to run beside a live learner of the same run and role: the actors would get two
// weight streams, and which one they follow would depend on timing.
Status GuardRunId(const idl::Participant& participant, const LearnerProcessOptions& o,
                  bool run_intrinsic, bool run_ac) {
  auto clash = [&](const idl::StatusMsg& s) {
    return (run_intrinsic && s.role == "learner-intrinsic") || (run_ac && s.role == "learner-ac");
  };
  CEMRRL_ASSIGN_OR_RETURN(std::optional<idl::StatusMsg> other,
                          idl::FindLiveConflict(participant, o.run_id, clash, o.guard_window,
                                                o.guard_quiet));
  if (!other) return OkStatus();
  return FailedPrecondition(fmt::format(
      "run '{}' on DDS domain {} already has a live {} (pid {}): refusing to start a second "
      "one with the same run id",
      o.run_id, o.domain_id, other->role, other->pid));
}

Status RunRoles(const LearnerProcessOptions& options, const StreamRange& streams,
                const std::atomic<bool>& stop) {
  LearnerProcessOptions o = options;  // outlives the roles, which keep a reference
  if (o.instance == 0) o.instance = NewInstance();
  CEMRRL_ASSIGN_OR_RETURN(idl::Participant participant,
                          idl::Participant::Create({o.domain_id, o.dds_config, o.security}));
  const bool run_intrinsic = o.role != LearnerRole::kActorCritic;
  const bool run_ac = o.role != LearnerRole::kIntrinsic;
  CEMRRL_RETURN_IF_ERROR(GuardRunId(participant, o, run_intrinsic, run_ac));
  std::unique_ptr<IntrinsicRole> intrinsic;
  std::unique_ptr<AcRole> ac;
  if (run_intrinsic) {
    CEMRRL_ASSIGN_OR_RETURN(intrinsic, IntrinsicRole::Create(participant, o, streams));
  }
  if (run_ac) {
    CEMRRL_ASSIGN_OR_RETURN(ac, AcRole::Create(participant, o, streams));
  }
  if (o.on_start) {
    CEMRRL_RETURN_IF_ERROR(o.on_start(ac ? &ac->learner() : nullptr,
                                      intrinsic ? &intrinsic->learner() : nullptr));
  }
  if (intrinsic) intrinsic->StartSession();
  if (ac) ac->StartSession();
  spdlog::info("learner: run '{}', domain {}, {} mode{}, {}, episodes of at most {} steps",
               o.run_id, o.domain_id, o.throughput ? "throughput" : "faithful",
               o.train.intrinsic_enabled ? "" : ", MR-SAC", StreamsText(streams),
               o.train.world.max_steps);

  // A failing role stops the other one too.
  std::atomic<bool> failed{false};
  const StopFn should_stop = [&] { return stop.load() || failed.load(); };
  Status intrinsic_status, ac_status;
  std::thread second;
  if (intrinsic && ac) {
    second = std::thread([&] {
      intrinsic_status = intrinsic->Run(should_stop);
      if (!intrinsic_status.ok()) failed.store(true);
    });
    ac_status = ac->Run(should_stop);
    if (!ac_status.ok()) failed.store(true);
    second.join();
  } else if (intrinsic) {
    intrinsic_status = intrinsic->Run(should_stop);
  } else {
    ac_status = ac->Run(should_stop);
  }
  if (o.on_exit) {
    o.on_exit(ac ? &ac->learner() : nullptr, intrinsic ? &intrinsic->learner() : nullptr,
              intrinsic && intrinsic->ActorsWriting());
  }
  CEMRRL_RETURN_IF_ERROR(intrinsic_status);
  return ac_status;
}

}  // namespace

Status RunLearnerProcess(const LearnerProcessOptions& o, const std::atomic<bool>& stop) {
  return RunRoles(o, StreamRange{}, stop);
}

Status RunLearnerProcess(const LearnerProcessOptions& o, const StreamRange& streams,
                         const std::atomic<bool>& stop) {
  if (streams.num_actors == 0) {
    return InvalidArgument("learner: distributed.num_actors must be >= 1 (the stream range)");
  }
  if (streams.envs_per_actor == 0) {
    return InvalidArgument("learner: distributed.envs_per_actor must be >= 1 (the stream range)");
  }
  return RunRoles(o, streams, stop);
}

}  // namespace cemrrl::run
