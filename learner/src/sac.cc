#include "cemrrl/learner/sac.h"

#include <utility>

#include "cemrrl/base/check.h"
#include "cemrrl/nn/squashed_gaussian.h"

namespace cemrrl::learner {

MultiRobotSac::MultiRobotSac(SacOptions options)
    : options_(std::move(options)), actor_config_(MakeActorConfig(options_)), rng_(options_.seed) {
  CEMRRL_CHECK_MSG(options_.dims.obs_dim > 0, "SacOptions.dims.obs_dim = %d",
                   options_.dims.obs_dim);
  for (SacAgent<float>& a : agents_) a = MakeSacAgent<float>(options_, &rng_);
}

void FillSacInputs(const Batch& batch, SacInputs<float>* in) {
  const int b = batch.size();
  const int od = static_cast<int>(batch.obs[0].rows());
  in->obs.resize(od, kRobots * b);
  in->next_obs.resize(od, kRobots * b);
  for (int k = 0; k < kRobots; ++k) {
    CEMRRL_CHECK(batch.obs[k].rows() == od && batch.obs[k].cols() == b);
    in->obs.middleCols(k * b, b) = batch.obs[k];
    in->next_obs.middleCols(k * b, b) = batch.next_obs[k];
  }
  in->action = batch.action;
  in->reward = batch.reward;
  in->r_int = batch.r_int;
  in->terminated = batch.terminated;  // truncated is deliberately not used: timeouts bootstrap
  in->success = batch.success;
}

std::array<SacStats, kRobots> MultiRobotSac::Update(const Batch& batch, double lr,
                                                    double beta, const CloneTerm& clone) {
  CEMRRL_CHECK_MSG(batch.size() > 0 && batch.obs[0].rows() == options_.dims.obs_dim,
                   "Update: batch of %d with obs_dim %d, expected obs_dim %d", batch.size(),
                   static_cast<int>(batch.obs[0].rows()), options_.dims.obs_dim);
  FillSacInputs(batch, &inputs_);
  // a' from all current actors, once per update, shared by the three critic targets.
  SampleNextActions(agents_, &rng_, &inputs_, &scratch_);
  std::array<SacStats, kRobots> stats;
  for (int i = 0; i < kRobots; ++i) stats[i] = UpdateRobot(i, lr, beta, clone);
  ++updates_;
  return stats;
}

std::array<double, kRobots> MultiRobotSac::Clone(const DemoBatch& demo, double lr) {
  std::array<double, kRobots> loss{};
  for (int i = 0; i < kRobots; ++i) {
    SacAgent<float>& a = agents_[i];
    a.actor_params.ZeroGrad();
    loss[i] = CloneLoss<float>(demo.obs[i], demo.action[i], 1.0f, options_.clone_objective, &a,
                              &scratch_);
    a.actor_adam.Step(&a.actor_params, lr);
  }
  return loss;
}

SacStats MultiRobotSac::UpdateRobot(int i, double lr, double beta, const CloneTerm& clone) {
  SacAgent<float>& a = agents_[i];
  SacStats st;
  // Critic step.
  float mean_q = 0;
  st.critic_loss = CriticLoss(options_, i, inputs_, &a, &scratch_, &mean_q);
  st.mean_q = mean_q;
  a.critic_adam.Step(&a.critic_params, lr);
  if (clone.actor_frozen) {
    st.alpha = options_.entropy_in_reward ? beta : a.alpha();
    nn::PolyakUpdate(a.critic_params, options_.tau, &a.target_params);
    return st;
  }

  // Actor step: CEMRRL puts beta where SAC has alpha_i.
  const float coef = options_.entropy_in_reward ? static_cast<float>(beta) : a.alpha();
  st.alpha = coef;
  scratch_.eps.resize(kActionDim, inputs_.size());
  nn::FillStandardNormal(&rng_, &scratch_.eps);
  float mean_log_prob = 0;
  st.actor_loss = ActorLoss<float>(i, inputs_, scratch_.eps, coef, &a, &scratch_, &mean_log_prob);
  st.mean_log_prob = mean_log_prob;
  if (clone.demo != nullptr && clone.weight > 0.0) {
    // scratch_.min_q holds min Q(o, a~) of the actor loss just computed.
    const float scale = static_cast<float>(clone.weight) * scratch_.min_q.cwiseAbs().mean();
    const nn::RowVector<float>* weights = nullptr;
    if (clone.q_filter) {
      st.anchored = QFilterWeights<float>(i, inputs_, clone.demo->action[i], &a, &scratch_);
      weights = &scratch_.anchor_weights;
    }
    st.clone_loss = CloneLoss<float>(clone.demo->obs[i], clone.demo->action[i], scale,
                                     options_.clone_objective, &a, &scratch_, weights);
  }
  a.actor_adam.Step(&a.actor_params, lr);

  // Temperature step (SAC only).
  if (!options_.entropy_in_reward) {
    st.alpha_loss = TemperatureLoss(options_.target_entropy, mean_log_prob, &a);
    a.alpha_adam.Step(&a.log_alpha, lr);
  }

  // Target critic: theta' <- tau theta + (1 - tau) theta'.
  nn::PolyakUpdate(a.critic_params, options_.tau, &a.target_params);
  return st;
}

Status MultiRobotSac::CheckFinite() const {
  for (int i = 0; i < kRobots; ++i) {
    const SacAgent<float>& a = agents_[i];
    const std::pair<const char*, const nn::ParamBuffer<float>*> nets[] = {
        {"actor", &a.actor_params}, {"critic", &a.critic_params}, {"log_alpha", &a.log_alpha}};
    for (const auto& [name, params] : nets) {
      if (!params->values().allFinite()) {
        return FailedPrecondition("robot " + std::to_string(i) + "'s " + name +
                                  " has non-finite parameters after update " +
                                  std::to_string(updates_));
      }
    }
  }
  return OkStatus();
}

void MultiRobotSac::VisitState(const StateVisitor& visit) {
  for (int i = 0; i < kRobots; ++i) {
    SacAgent<float>& a = agents_[i];
    const std::string p = "robot" + std::to_string(i) + ".";
    visit(p + "actor", &a.actor_params, &a.actor_adam);
    visit(p + "critic", &a.critic_params, &a.critic_adam);
    visit(p + "critic_target", &a.target_params, nullptr);
    visit(p + "log_alpha", &a.log_alpha, &a.alpha_adam);
  }
}

}  // namespace cemrrl::learner
