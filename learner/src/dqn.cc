#include "cemrrl/learner/dqn.h"

#include <cmath>
#include <numbers>
#include <utility>

#include "cemrrl/base/check.h"
#include "cemrrl/nn/loss.h"

namespace cemrrl::learner {

nn::DiscreteActions DiscreteActionsFor(const sim::WorldModel& world, int speeds, int turn_rates,
                                       int headings) {
  CEMRRL_CHECK(speeds > 0 && turn_rates > 0 && headings > 0);
  nn::DiscreteActions out;
  out.table.push_back({0.0f, 0.0f});  // stop
  for (int k = 1; k <= speeds; ++k) {
    // Exponential spacing: fine control at low speed, where a crowd needs it.
    const double fraction = (std::exp(static_cast<double>(k) / speeds) - 1.0) / (std::numbers::e - 1.0);
    if (world.kinematics == sim::Kinematics::kUnicycle) {
      for (int j = 0; j < turn_rates; ++j) {
        const double turn = turn_rates == 1 ? 0.0 : -1.0 + 2.0 * j / (turn_rates - 1);
        out.table.push_back({static_cast<float>(fraction), static_cast<float>(turn)});
      }
    } else {
      // (v_x, v_y) = gain v_max a, clipped to v_max: a of norm fraction / gain is that speed.
      const double norm = fraction / world.holonomic_gain;
      for (int h = 0; h < headings; ++h) {
        const double theta = 2.0 * std::numbers::pi * h / headings;
        out.table.push_back(
            {static_cast<float>(norm * std::cos(theta)), static_cast<float>(norm * std::sin(theta))});
      }
    }
  }
  return out;
}

nn::ActorConfig MakeQPolicyConfig(const DqnOptions& o) {
  nn::ActorConfig c;
  c.encoder.obs_dim = o.dims.obs_dim;
  c.encoder.attention = o.attention;
  c.encoder.self_dim = o.dims.self_dim;
  c.encoder.row_dim = o.dims.row_dim;
  c.encoder.rows = o.attention ? o.dims.att_rows : 0;
  c.encoder.shape = o.attention_shape;
  c.hidden = o.hidden;
  c.action_dim = kActionDim;
  c.head = nn::PolicyHead::kEpsilonGreedyQ;
  c.actions = o.actions;
  c.epsilon = o.epsilon;
  return c;
}

template <typename T>
DqnAgent<T> MakeDqnAgent(const DqnOptions& o, Rng* rng) {
  DqnAgent<T> a;
  const nn::ActorConfig config = MakeQPolicyConfig(o);
  nn::ParamLayout layout;
  a.q = nn::QNet<T>(&layout, nn::PolicyPrefix(config), config);
  a.params = nn::ParamBuffer<T>(layout);
  a.target = nn::ParamBuffer<T>(std::move(layout));
  a.q.Init(&a.params, rng);
  a.target.CopyValuesFrom(a.params);
  a.adam = nn::Adam<T>(a.params.size(), o.adam);
  return a;
}

template <typename T>
void DoubleDqnTarget(const DqnOptions& o, int robot, const DqnInputs<T>& in,
                     const DqnAgent<T>& agent, DqnScratch<T>* s) {
  const int b = in.size();
  // Online network chooses a*, ...
  const nn::Matrix<T>& online_next = agent.q.Forward(agent.params, in.next_obs, &s->probe);
  s->next_greedy.resize(b);
  for (int j = 0; j < b; ++j) s->next_greedy[j] = nn::Argmax<T>(online_next.col(j));
  // ... the target network values it: the decoupling that keeps max from overestimating.
  const nn::Matrix<T>& target_next = agent.q.Forward(agent.target, in.next_obs, &s->probe);
  const bool follower_goes_on = o.followers_bootstrap_at_goal && robot > 0;
  s->target_q.resize(b);
  for (int j = 0; j < b; ++j) {
    const T done = follower_goes_on ? in.terminated(j) - in.success(j) : in.terminated(j);
    s->target_q(j) = static_cast<T>(o.reward_scale) * in.reward(j) +
                     (T(1) - done) * static_cast<T>(o.gamma_step) *
                         target_next(s->next_greedy[j], j);
  }
}

template <typename T>
T DqnLoss(const DqnOptions& o, int robot, const DqnInputs<T>& in, DqnAgent<T>* agent,
          DqnScratch<T>* s, T* mean_q) {
  const int b = in.size();
  CEMRRL_CHECK(static_cast<int>(in.action.size()) == b);
  DoubleDqnTarget(o, robot, in, *agent, s);
  const nn::Matrix<T>& q = agent->q.Forward(agent->params, in.obs, &s->online);
  s->q_taken_m.resize(1, b);
  for (int j = 0; j < b; ++j) s->q_taken_m(0, j) = q(in.action[j], j);
  s->target_m = s->target_q;
  const T loss = nn::HuberLoss<T>(s->q_taken_m, s->target_m, static_cast<T>(o.huber_delta),
                                  &s->d_taken);
  if (mean_q != nullptr) *mean_q = s->q_taken_m.mean();
  // Only the taken action's output receives a gradient.
  s->dq.setZero(q.rows(), b);
  for (int j = 0; j < b; ++j) s->dq(in.action[j], j) = s->d_taken(0, j);
  agent->params.ZeroGrad();
  agent->q.Backward(&agent->params, &s->online, s->dq);
  return loss;
}

void FillDqnInputs(const Batch& batch, int robot, const nn::DiscreteActions& actions,
                   DqnInputs<float>* in) {
  const int b = batch.size();
  in->obs = batch.obs[robot];
  in->next_obs = batch.next_obs[robot];
  in->action.resize(b);
  for (int j = 0; j < b; ++j) {
    const float a[kActionDim] = {batch.action(kActionDim * robot, j),
                                 batch.action(kActionDim * robot + 1, j)};
    in->action[j] = actions.IndexOf(a);
  }
  in->reward = batch.reward.row(robot);
  in->terminated = batch.terminated;  // truncated deliberately unused: timeouts bootstrap
  in->success = batch.success;
}

MultiRobotDqn::MultiRobotDqn(DqnOptions options)
    : options_(std::move(options)), policy_config_(MakeQPolicyConfig(options_)) {
  CEMRRL_CHECK_MSG(options_.dims.obs_dim > 0, "DqnOptions.dims.obs_dim = %d",
                   options_.dims.obs_dim);
  CEMRRL_CHECK_MSG(options_.actions.size() > 0, "DqnOptions.actions is empty");
  CEMRRL_CHECK(options_.target_update_interval > 0);
  Rng rng(options_.seed);
  for (DqnAgent<float>& a : agents_) a = MakeDqnAgent<float>(options_, &rng);
}

std::array<DqnStats, kRobots> MultiRobotDqn::Update(const Batch& batch, double lr) {
  CEMRRL_CHECK_MSG(batch.size() > 0 && batch.obs[0].rows() == options_.dims.obs_dim,
                   "Update: batch of %d with obs_dim %d, expected obs_dim %d", batch.size(),
                   static_cast<int>(batch.obs[0].rows()), options_.dims.obs_dim);
  std::array<DqnStats, kRobots> stats;
  for (int i = 0; i < kRobots; ++i) {
    DqnAgent<float>& a = agents_[i];
    FillDqnInputs(batch, i, options_.actions, &inputs_);
    float mean_q = 0;
    stats[i].td_loss = DqnLoss<float>(options_, i, inputs_, &a, &scratch_, &mean_q);
    stats[i].mean_q = mean_q;
    a.adam.Step(&a.params, lr);
  }
  ++updates_;
  if (updates_ % options_.target_update_interval == 0) {
    for (DqnAgent<float>& a : agents_) a.target.CopyValuesFrom(a.params);
  }
  return stats;
}

Status MultiRobotDqn::CheckFinite() const {
  for (int i = 0; i < kRobots; ++i) {
    if (!agents_[i].params.values().allFinite()) {
      return FailedPrecondition("robot " + std::to_string(i) +
                                "'s Q-network has non-finite parameters after update " +
                                std::to_string(updates_));
    }
  }
  return OkStatus();
}

void MultiRobotDqn::VisitState(const StateVisitor& visit) {
  for (int i = 0; i < kRobots; ++i) {
    DqnAgent<float>& a = agents_[i];
    const std::string p = "robot" + std::to_string(i) + ".";
    visit(p + "q", &a.params, &a.adam);
    visit(p + "q_target", &a.target, nullptr);
  }
}

#define CEMRRL_DQN_INSTANTIATE(T)                                                            \
  template DqnAgent<T> MakeDqnAgent<T>(const DqnOptions&, Rng*);                           \
  template void DoubleDqnTarget<T>(const DqnOptions&, int, const DqnInputs<T>&,            \
                                   const DqnAgent<T>&, DqnScratch<T>*);                    \
  template T DqnLoss<T>(const DqnOptions&, int, const DqnInputs<T>&, DqnAgent<T>*,         \
                        DqnScratch<T>*, T*);
CEMRRL_DQN_INSTANTIATE(float)
CEMRRL_DQN_INSTANTIATE(double)
#undef CEMRRL_DQN_INSTANTIATE

}  // namespace cemrrl::learner
