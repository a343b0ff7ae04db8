// The networks of one robot in CTDE SAC (docs/behaviour.md §5.1): actor pi^i on o^i, centralised twin-Q
// critic Q^i on [features(o^0) ‖ features(o^1) ‖ features(o^2) ‖ a^0 a^1 a^2] with a target
// copy, and the learned log temperature. Templated so tests can run them in double.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/learner/batch.h"
#include "cemrrl/learner/sac_options.h"
#include "cemrrl/nn/adam.h"
#include "cemrrl/nn/mlp.h"
#include "cemrrl/nn/param_buffer.h"
#include "cemrrl/nn/policy.h"

namespace cemrrl::learner {

template <typename T>
struct CriticCache {
  nn::Matrix<T> features;    // attention: encoder output [feature_dim, 3B]
  nn::Matrix<T> input;       // [3 feature_dim + 6, B]
  nn::Matrix<T> d_input;     // dL/d input
  nn::Matrix<T> d_features;  // attention: [feature_dim, 3B]
  nn::ObsEncoderCache<T> enc;
  nn::MlpCache<T> mlp;
  // Separate twins: the second network's cache, both heads stacked, input-grad scratch.
  nn::MlpCache<T> mlp2;
  nn::Matrix<T> q, d_input2;
};

// Observations enter stacked: obs [obs_dim, 3B], robot k's samples in columns [kB, (k+1)B).
template <typename T>
class CriticNet {
 public:
  CriticNet() = default;
  // Declares "<prefix>.enc.*" (attention: ONE encoder applied to every robot's obs) and
  // "<prefix>.mlp.*" with sizes {3 feature_dim + 6, hidden..., 2}.
  CriticNet(nn::ParamLayout* layout, const std::string& prefix, const nn::EncoderConfig& enc,
            const std::vector<int>& hidden, CriticStyle style = {});

  int feature_dim() const { return encoder_.out_dim(); }
  // Row of robot k's first action component in the critic input.
  int action_row(int robot) const { return kRobots * feature_dim() + kActionDim * robot; }

  void Init(nn::ParamBuffer<T>* p, Rng* rng) const;
  // q [2, B] (row 0 = Q1, row 1 = Q2) for stacked obs [obs_dim, 3B] and action [6, B].
  const nn::Matrix<T>& Forward(const nn::ParamBuffer<T>& p, const nn::ConstMatrixRef<T>& obs,
                               const nn::ConstMatrixRef<T>& action, CriticCache<T>* c) const;
  // Accumulates parameter grads from dq [2, B] of the last Forward.
  void Backward(nn::ParamBuffer<T>* p, CriticCache<T>* c, const nn::ConstMatrixRef<T>& dq) const;
  // *d_action [2, B] = dL/d a^robot from dq, parameters frozen (GradMode::kInputOnly).
  void ActionGrad(nn::ParamBuffer<T>* p, CriticCache<T>* c, const nn::ConstMatrixRef<T>& dq,
                  int robot, nn::Matrix<T>* d_action) const;
  const CriticStyle& style() const { return style_; }

 private:
  // Backward of dq [2, B] through the head network(s); dL/d input into c->d_input if asked.
  void BackwardHeads(nn::ParamBuffer<T>* p, CriticCache<T>* c, const nn::ConstMatrixRef<T>& dq,
                     nn::GradMode mode, bool want_input) const;

  nn::ObsEncoder<T> encoder_;
  CriticStyle style_;
  nn::Mlp<T> mlp_;   // both heads, or Q1 alone with separate twins
  nn::Mlp<T> mlp2_;  // Q2 with separate twins
};

// Everything one robot learns, with its optimizer states.
template <typename T>
struct SacAgent {
  nn::ActorNet<T> actor;
  nn::ParamBuffer<T> actor_params;  // layout "actor.*" == nn::Policy's (weight push)
  nn::Adam<T> actor_adam;
  CriticNet<T> critic;
  nn::ParamBuffer<T> critic_params, target_params;
  nn::Adam<T> critic_adam;
  nn::ParamBuffer<T> log_alpha;  // one value, "log_alpha" [1, 1]
  nn::Adam<T> alpha_adam;

  T alpha() const { return std::exp(log_alpha.values()(0)); }
};

// The actor / critic configurations SacOptions implies.
nn::ActorConfig MakeActorConfig(const SacOptions& options);
nn::EncoderConfig MakeEncoderConfig(const SacOptions& options);

// Builds and initialises (PyTorch defaults, target = online, log alpha = log initial_alpha)
// one agent, drawing from rng: actor first, then critic.
template <typename T>
SacAgent<T> MakeSacAgent(const SacOptions& options, Rng* rng);

extern template class CriticNet<float>;
extern template class CriticNet<double>;

}  // namespace cemrrl::learner
