// MultiRobotDqn: the value-based baseline MR-Att-RL (docs/behaviour.md §5.8). Each robot has
// its own double DQN on its own attention-view observation (decentralised training and
// execution: robot i's Q-network never sees the other robots' observations or actions
// except as the rows of o^i), learning from its own reward stream r^i of the shared episodes,
// with a hard-copied target network and the Huber loss. Templated so tests can run the loss
// in double.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/learner/batch.h"
#include "cemrrl/nn/adam.h"
#include "cemrrl/nn/attention.h"
#include "cemrrl/nn/discrete_actions.h"
#include "cemrrl/nn/param_buffer.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/nn/schedule.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::learner {

struct DqnOptions {
  Dims dims;                            // obs_dim (+ att_rows, self_dim, row_dim)
  std::vector<int> hidden = {256, 256};  // networks.critic_hidden
  bool attention = true;                // false only in tests (MLP view)
  nn::AttentionShape attention_shape;   // d = 64, 4 heads, FFN 256
  nn::DiscreteActions actions;          // DiscreteActionsFor(world, ...)
  nn::EpsilonSchedule epsilon;          // what the actors explore with (ActorConfig)
  double gamma_step = 0.99;             // as SAC's (sac.gamma, sac.discount_rule)
  double reward_scale = 1.0;            // s, as SAC's
  double huber_delta = 1.0;
  int64_t target_update_interval = 200;  // updates between hard target copies
  // As SAC's (docs/behaviour.md §8.1): a follower's target bootstraps through the leader's
  // success.
  bool followers_bootstrap_at_goal = false;
  uint64_t seed = 0;                    // network initialisation
  nn::AdamConfig adam;                  // PyTorch defaults
};

// A stop action plus `speeds` forward speeds (e^(k/S) - 1) / (e - 1) of v_max, k = 1..S (as
// CrowdNav's value-based policies), combined with, for a unicycle, `turn_rates` turn rates
// evenly spread over [-w_max, w_max], or, holonomic, `headings` world-frame directions
// evenly spread over [0, 2 pi). Each row is the policy action in [-1, 1]^2 that the world's
// action mapping (docs/behaviour.md §1) turns into that command.
nn::DiscreteActions DiscreteActionsFor(const sim::WorldModel& world, int speeds, int turn_rates,
                                       int headings);

// What every robot's actors run: the Q-network with the epsilon-greedy head.
nn::ActorConfig MakeQPolicyConfig(const DqnOptions& options);

template <typename T>
struct DqnAgent {
  nn::QNet<T> q;
  nn::ParamBuffer<T> params;  // online, "q.*" == the actors' nn::Policy layout
  nn::ParamBuffer<T> target;  // hard copy of params every target_update_interval updates
  nn::Adam<T> adam;
};

// Builds and initialises (PyTorch defaults, target = online) one agent from rng.
template <typename T>
DqnAgent<T> MakeDqnAgent(const DqnOptions& options, Rng* rng);

// One robot's part of a mini-batch (B columns).
template <typename T>
struct DqnInputs {
  nn::Matrix<T> obs, next_obs;  // [obs_dim, B]
  std::vector<int> action;      // [B] table index of the stored action
  nn::RowVector<T> reward;      // [1, B] r^i, extrinsic
  nn::RowVector<T> terminated;  // [1, B] collision or success (timeouts bootstrap)
  nn::RowVector<T> success;     // [1, B] read only with followers_bootstrap_at_goal
  int size() const { return static_cast<int>(obs.cols()); }
};

template <typename T>
struct DqnScratch {
  nn::QCache<T> online, probe;
  nn::Matrix<T> target_q_next, dq, q_taken_m, target_m, d_taken;
  nn::RowVector<T> target_q, q_taken;
  std::vector<int> next_greedy;
};

// Robot i's Double DQN target, into s->target_q [1, B]: the online network picks
// a* = argmax_k Q(o', k), the target network values it:
//   y = s r^i + (1 - done^i) gamma_step Q_target(o', a*)
// with done^i = terminated, or terminated - success for a follower (i > 0) when
// followers_bootstrap_at_goal.
template <typename T>
void DoubleDqnTarget(const DqnOptions& options, int robot, const DqnInputs<T>& in,
                     const DqnAgent<T>& agent, DqnScratch<T>* s);

// Huber(Q(o, a) - y) of robot i over the batch, y from DoubleDqnTarget (computed here);
// leaves dL/dtheta in agent->params.grads() (zeroed first) and E[Q(o, a)] in *mean_q.
template <typename T>
T DqnLoss(const DqnOptions& options, int robot, const DqnInputs<T>& in, DqnAgent<T>* agent,
          DqnScratch<T>* s, T* mean_q);

// What one robot's update did (loss before the step).
struct DqnStats {
  double td_loss = 0;  // Huber loss of the TD error
  double mean_q = 0;   // E[Q(o, a)] on the stored actions
};

class MultiRobotDqn {
 public:
  // Builds and initialises the 3 agents from options.seed (deterministic).
  explicit MultiRobotDqn(DqnOptions options);

  const DqnOptions& options() const { return options_; }
  const nn::ActorConfig& policy_config() const { return policy_config_; }

  // One Adam step of every robot's Q-network at step size lr on the batch; after every
  // target_update_interval-th update the target networks become copies of the online ones.
  std::array<DqnStats, kRobots> Update(const Batch& batch, double lr);

  const DqnAgent<float>& agent(int i) const { return agents_.at(i); }
  DqnAgent<float>& agent(int i) { return agents_.at(i); }
  // FailedPrecondition naming the first robot whose Q-network holds a NaN or an infinity.
  Status CheckFinite() const;
  // Checkpoint hook: "robot<i>.q" (with its Adam) and "robot<i>.q_target" (adam == nullptr).
  using StateVisitor =
      std::function<void(const std::string& name, nn::ParamBuffer<float>*, nn::Adam<float>*)>;
  void VisitState(const StateVisitor& visit);
  int64_t updates() const { return updates_; }
  void set_updates(int64_t n) { updates_ = n; }

 private:
  DqnOptions options_;
  nn::ActorConfig policy_config_;
  std::array<DqnAgent<float>, kRobots> agents_;
  DqnInputs<float> inputs_;
  DqnScratch<float> scratch_;
  int64_t updates_ = 0;
};

// Robot i's columns of a Batch in the loss layout, actions mapped back to table indices.
void FillDqnInputs(const Batch& batch, int robot, const nn::DiscreteActions& actions,
                   DqnInputs<float>* in);

}  // namespace cemrrl::learner
