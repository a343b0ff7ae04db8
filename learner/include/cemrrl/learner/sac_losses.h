// The three SAC losses of docs/behaviour.md §5.2, one function each, shared by MR-SAC and CEMRRL. Each
// returns the scalar loss and leaves dLoss/dtheta in the corresponding ParamBuffer's grads
// (zeroed first); the optimizer steps are the caller's (MultiRobotSac::Update).
#pragma once

#include <array>

#include "cemrrl/base/rng.h"
#include "cemrrl/learner/batch.h"
#include "cemrrl/learner/sac_nets.h"
#include "cemrrl/learner/sac_options.h"

namespace cemrrl::learner {

// One mini-batch in the layout the losses read (B columns).
template <typename T>
struct SacInputs {
  nn::Matrix<T> obs, next_obs;         // [obs_dim, 3B] stacked, robot k in columns [kB, (k+1)B)
  nn::Matrix<T> action;                // [6, B] stored joint action
  nn::Matrix<T> reward;                // [3, B] extrinsic, per robot
  nn::RowVector<T> r_int, terminated;  // [1, B]; terminated only (timeouts bootstrap)
  nn::RowVector<T> success;            // [1, B] terminated at the leader's goal; read only
                                       // when followers_bootstrap_at_goal
  nn::Matrix<T> next_action;           // [6, B] a' ~ pi(.|o') from ALL current actors
  nn::Matrix<T> next_log_prob;         // [3, B] log pi^k(a'^k | o'^k)
  int size() const { return static_cast<int>(action.cols()); }
};

// Preallocated intermediates (one per learner; no allocation once B is fixed).
template <typename T>
struct SacScratch {
  CriticCache<T> critic, target;
  nn::ActorCache<T> actor;
  nn::Matrix<T> eps;  // [2, B]
  nn::Matrix<T> q_grad, joint_action, d_action;
  nn::RowVector<T> min_q_next, next_value, target_q, min_q, per_sample, d_mean, d_min, d_log_prob;
  nn::ActorCache<T> clone;  // behaviour cloning
  nn::Matrix<T> clone_u, clone_d_trunk;
  nn::RowVector<T> clone_log_prob;
  nn::RowVector<T> anchor_q, anchor_weights;  // the Q-filter
};

// a'^k = tanh(mu + sigma eps) for every robot k on o'^k with fresh eps from rng; fills
// in->next_action and in->next_log_prob.
template <typename T>
void SampleNextActions(const std::array<SacAgent<T>, kRobots>& agents, Rng* rng,
                       SacInputs<T>* in, SacScratch<T>* s);

// Twin-Q loss of robot i against
//   y = s (r_ext^i + c r_int) + (1 - terminated) gamma_step (min Q'^i(o', a') - alpha_i log pi^i(a'^i|o'^i))
// with the -alpha log pi term dropped when entropy_in_reward; with
// followers_bootstrap_at_goal a follower (i > 0) bootstraps through the leader's success,
// (1 - terminated + success). Leaves y in s->target_q and
// E[min Q(o, a)] in *mean_q.
template <typename T>
T CriticLoss(const SacOptions& o, int i, const SacInputs<T>& in, SacAgent<T>* agent,
             SacScratch<T>* s, T* mean_q);

// L = E[coef log pi^i(a~^i|o^i) - min Q^i(o, a~^i, a^{-i})], a~^i reparameterised with
// noise eps [2, B], a^{-i} the stored actions; coef = alpha_i (SAC) or beta (CEMRRL).
// Critic parameters are frozen (their grads are not touched). *mean_log_prob = E[log pi].
template <typename T>
T ActorLoss(int i, const SacInputs<T>& in, const nn::ConstMatrixRef<T>& eps, T coef,
            SacAgent<T>* agent, SacScratch<T>* s, T* mean_log_prob);

// Behaviour cloning of robot i's actor on teacher pairs (obs [obs_dim, B], action [2, B]).
//   kLikelihood:   L_bc = -E[log pi^i(a_d | o_d)], so sigma learns how well the teacher can
//                  be imitated as mu learns its action. Teacher actions are pulled to within
//                  kCloneActionBound of the bounds: tanh never reaches the +-1 a saturating
//                  controller commands.
//   kSquaredError: L_bc = E||tanh(mu^i(o_d)) - a_d||^2 (TD3+BC's term), mu only. The
//                  likelihood lets sigma grow where the teacher is hard to imitate, which
//                  down-weights exactly the near-collision states that decide an episode.
// Adds scale * dL_bc/dtheta to the actor's grads (not zeroed: the term joins the SAC actor
// loss). Returns L_bc. `weights` [1, B] (kSquaredError only; null: all 1) weighs each
// sample's term, still averaged over all B: a 0 drops a sample without strengthening the
// others.
inline constexpr double kCloneActionBound = 0.98;
template <typename T>
T CloneLoss(const nn::ConstMatrixRef<T>& obs, const nn::ConstMatrixRef<T>& action, T scale,
            CloneObjective objective, SacAgent<T>* agent, SacScratch<T>* s,
            const nn::RowVector<T>* weights = nullptr);

// The Q-filter's weights for robot i: 1 where min Q^i(o, a_anchor^i, a^{-i}) >= s->min_q
// (the actor loss's min Q^i(o, a~^i, a^{-i}), so call it after ActorLoss), else 0, in
// s->anchor_weights. Critic parameters are not touched. Returns their mean.
template <typename T>
T QFilterWeights(int i, const SacInputs<T>& in, const nn::ConstMatrixRef<T>& anchor_action,
                 SacAgent<T>* agent, SacScratch<T>* s);

// CleanRL's form in the log-temperature parameter: J = -log alpha_i (E[log pi^i] + H-bar),
// so the step raises alpha while the entropy is below H-bar and lowers it above.
template <typename T>
T TemperatureLoss(double target_entropy, T mean_log_prob, SacAgent<T>* agent);

}  // namespace cemrrl::learner
