#include "cemrrl/learner/learner_process.h"

#include <spdlog/spdlog.h>

#include <thread>

#include "roles.h"

namespace cemrrl::learner {

Result<LearnerRole> ParseLearnerRole(std::string_view text) {
  if (text == "intrinsic") return LearnerRole::kIntrinsic;
  if (text == "actor-critic") return LearnerRole::kActorCritic;
  if (text == "both") return LearnerRole::kBoth;
  return InvalidArgument("--role '" + std::string(text) +
                         "': expected intrinsic, actor-critic or both");
}

Status RunLearnerProcess(const LearnerProcessOptions& o, const std::atomic<bool>& stop) {
  CEMRRL_ASSIGN_OR_RETURN(idl::Participant participant,
                          idl::Participant::Create({o.domain_id, o.dds_config}));
  const bool run_intrinsic = o.role != LearnerRole::kActorCritic;
  const bool run_ac = o.role != LearnerRole::kIntrinsic;
  std::unique_ptr<IntrinsicRole> intrinsic;
  std::unique_ptr<AcRole> ac;
  if (run_intrinsic) {
    CEMRRL_ASSIGN_OR_RETURN(intrinsic, IntrinsicRole::Create(participant, o));
  }
  if (run_ac) {
    CEMRRL_ASSIGN_OR_RETURN(ac, AcRole::Create(participant, o));
  }
  if (o.on_start) {
    CEMRRL_RETURN_IF_ERROR(o.on_start(ac ? &ac->learner() : nullptr,
                                      intrinsic ? &intrinsic->learner() : nullptr));
  }
  if (intrinsic) intrinsic->StartSession();
  if (ac) ac->StartSession();
  spdlog::info("learner: run '{}', domain {}, {} mode{}", o.run_id, o.domain_id,
               o.throughput ? "throughput" : "faithful", o.train.intrinsic_enabled ? "" : ", MR-SAC");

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
  if (o.on_exit) o.on_exit(ac ? &ac->learner() : nullptr, intrinsic ? &intrinsic->learner() : nullptr);
  CEMRRL_RETURN_IF_ERROR(intrinsic_status);
  return ac_status;
}

}  // namespace cemrrl::learner
