// Policy networks shared by the actor process and the learners (docs/behaviour.md §5.1). ObsEncoder turns a
// per-robot observation into features: the observation itself (MLP) or, for -Att, the self
// part ‖ the attention encoder's mean over the rows. ActorNet = encoder → MLP trunk → 2A
// squashed-Gaussian parameters; QNet = encoder → MLP → one Q value per discrete action
// (MR-Att-RL, §5.8). Policy wraps one float network of either kind for acting at batch 1.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/base/rng.h"
#include "cemrrl/nn/attention.h"
#include "cemrrl/nn/discrete_actions.h"
#include "cemrrl/nn/mlp.h"
#include "cemrrl/nn/param_buffer.h"
#include "cemrrl/nn/schedule.h"
#include "cemrrl/nn/squashed_gaussian.h"

namespace cemrrl::nn {

// Observation layout (docs/behaviour.md §4): attention obs = [self (self_dim) ‖ rows × row_dim].
struct EncoderConfig {
  int obs_dim = 0;
  bool attention = false;
  int self_dim = 9;
  int rows = 0;  // attention only; obs_dim == self_dim + rows * row_dim (CHECK)
  int row_dim = 10;
  AttentionShape shape;  // in_dim is set to row_dim
};

template <typename T>
struct ObsEncoderCache {
  Matrix<T> rows;      // [row_dim, N·R] the rows, sample-major
  Matrix<T> pooled;    // [d, N] attention output
  Matrix<T> d_pooled;  // [d, N]
  AttentionCache<T> att;
};

template <typename T>
class ObsEncoder {
 public:
  ObsEncoder() = default;
  // Declares the attention encoder as "<prefix>.*" when attention; nothing for the MLP view.
  ObsEncoder(ParamLayout* layout, const std::string& prefix, EncoderConfig config);

  const EncoderConfig& config() const { return config_; }
  bool attention() const { return config_.attention; }
  // Feature width: obs_dim (MLP) or self_dim + model_dim (attention).
  int out_dim() const;

  void Init(ParamBuffer<T>* p, Rng* rng) const;
  // *features [out_dim, N] for obs [obs_dim, N] (a copy of obs for the MLP view).
  void Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& obs, Matrix<T>* features,
               ObsEncoderCache<T>* cache) const;
  // Accumulates parameter grads from d_features [out_dim, N] of the last Forward (the
  // gradient w.r.t. the observation is not needed anywhere and is not computed).
  void Backward(ParamBuffer<T>* p, ObsEncoderCache<T>* cache,
                const ConstMatrixRef<T>& d_features) const;

 private:
  EncoderConfig config_;
  AttentionEncoder<T> att_;
};

// What a policy network's output means.
enum class PolicyHead {
  kSquashedGaussian,  // SAC actors: (mu, log sigma), a = tanh(mu + sigma eps)
  kEpsilonGreedyQ,    // MR-Att-RL: Q(o, k) for every row k of `actions`, epsilon-greedy
};

struct ActorConfig {
  EncoderConfig encoder;
  std::vector<int> hidden = {256, 256};
  int action_dim = 2;
  PolicyHead head = PolicyHead::kSquashedGaussian;
  DiscreteActions actions;  // kEpsilonGreedyQ: the action of each Q output
  EpsilonSchedule epsilon;  // kEpsilonGreedyQ: exploration against the policy version
};

// The parameter-name prefix of the policy network: "actor" (SAC) or "q" (MR-Att-RL). The
// checkpoint block of robot i's policy is "robot<i>.<prefix>".
const char* PolicyPrefix(const ActorConfig& config);

template <typename T>
struct ActorCache {
  Matrix<T> features;
  ObsEncoderCache<T> enc;
  MlpCache<T> mlp;
  SquashedGaussianCache<T> dist;
  Matrix<T> d_trunk, d_features;
};

template <typename T>
class ActorNet {
 public:
  ActorNet() = default;
  // Declares "<prefix>.enc.*" (attention) and "<prefix>.mlp.*": trunk sizes
  // {features, hidden..., 2 * action_dim}, ReLU.
  ActorNet(ParamLayout* layout, const std::string& prefix, ActorConfig config);

  const ActorConfig& config() const { return config_; }
  int action_dim() const { return config_.action_dim; }

  // PyTorch-default init of every layer, deterministic in rng.
  void Init(ParamBuffer<T>* p, Rng* rng) const;
  // Zeroes the last layer's mu rows (weights and biases): mu = 0, so tanh(mu) = 0, for every
  // observation; log sigma keeps its init.
  void ZeroMeanOutput(ParamBuffer<T>* p) const;
  // Trunk output [2A, N] (mu; raw log sigma) for obs [obs_dim, N].
  const Matrix<T>& Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& obs,
                           ActorCache<T>* cache) const;
  // Forward + reparameterised sample with noise eps [A, N]: cache->dist.action / .log_prob.
  void Sample(const ParamBuffer<T>& p, const ConstMatrixRef<T>& obs,
              const ConstMatrixRef<T>& eps, ActorCache<T>* cache) const;
  // Backward of L(action, log_prob) for the last Sample: dL/d action [A, N] (may be empty)
  // and dL/d log_prob [1, N]; accumulates parameter grads into p->grads().
  void Backward(ParamBuffer<T>* p, ActorCache<T>* cache, const ConstMatrixRef<T>& d_action,
                const Eigen::Ref<const RowVector<T>>& d_log_prob) const;
  // Backward from dL/d trunk [2A, N] of the last Forward (losses on mu and log sigma
  // directly, e.g. behaviour cloning); accumulates parameter grads. Overwrites c->d_trunk.
  void BackwardTrunk(ParamBuffer<T>* p, ActorCache<T>* c, const ConstMatrixRef<T>& d_trunk) const;

 private:
  ActorConfig config_;
  ObsEncoder<T> encoder_;
  Mlp<T> mlp_;
};

template <typename T>
struct QCache {
  Matrix<T> features;
  ObsEncoderCache<T> enc;
  MlpCache<T> mlp;
  Matrix<T> d_features;
};

// A value network on one robot's own observation (MR-Att-RL, docs/behaviour.md §5.8).
template <typename T>
class QNet {
 public:
  QNet() = default;
  // Declares "<prefix>.enc.*" (attention) and "<prefix>.mlp.*": sizes {features, hidden...,
  // config.actions.size()}, ReLU.
  QNet(ParamLayout* layout, const std::string& prefix, ActorConfig config);

  const ActorConfig& config() const { return config_; }
  int num_actions() const { return config_.actions.size(); }

  // PyTorch-default init of every layer, deterministic in rng.
  void Init(ParamBuffer<T>* p, Rng* rng) const;
  // Q values [num_actions, N] for obs [obs_dim, N].
  const Matrix<T>& Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& obs,
                           QCache<T>* cache) const;
  // Accumulates parameter grads from dq = dL/dQ [num_actions, N] of the last Forward.
  void Backward(ParamBuffer<T>* p, QCache<T>* cache, const ConstMatrixRef<T>& dq) const;

 private:
  ActorConfig config_;
  ObsEncoder<T> encoder_;
  Mlp<T> mlp_;
};

// One robot's policy for acting (actor process, evaluation). Not thread-safe: one per thread.
class Policy {
 public:
  // Parameters initialised from init_seed (normally overwritten by LoadValues).
  explicit Policy(ActorConfig config, uint64_t init_seed = 0);

  const ActorConfig& config() const { return config_; }
  int obs_dim() const { return config_.encoder.obs_dim; }
  uint64_t fingerprint() const { return params_.fingerprint(); }
  // Flat parameter export (the layout of the learner's actor of the same config).
  std::span<const float> values() const;
  // Imports a flat block: FailedPrecondition on a fingerprint mismatch, InvalidArgument on
  // a size mismatch (the policy is unchanged on error).
  Status LoadValues(std::span<const float> flat, uint64_t fingerprint);
  ParamBuffer<float>& params() { return params_; }

  // The version of the loaded weights (actor-critic updates behind them): the epsilon-greedy
  // head explores with config().epsilon.At(version); the Gaussian head ignores it.
  void SetVersion(int64_t version);
  double epsilon() const { return epsilon_; }

  // Batch-1 action in [-1, 1]^A and its behaviour log-prob. Gaussian head, stochastic:
  // a = tanh(mu + sigma eps), eps from rng; deterministic: a = tanh(mu). Epsilon-greedy
  // head: the table row of argmax Q, or with probability epsilon a uniformly random row
  // (stochastic only), and the log of that row's probability. Deterministic acting never
  // touches rng (may be null). No allocation after the first call. CHECKs obs.size() ==
  // obs_dim and action.size() == action_dim.
  void Act(std::span<const float> obs, Rng* rng, bool deterministic, std::span<float> action,
           float* log_prob);

 private:
  ActorConfig config_;
  ActorNet<float> net_;
  QNet<float> qnet_;
  ParamBuffer<float> params_;
  ActorCache<float> cache_;
  QCache<float> qcache_;
  Matrix<float> eps_;
  double epsilon_ = 0.0;
};

// Layout the policy network of `config` declares (for fingerprints without building one),
// under `prefix` ("" = PolicyPrefix(config)).
ParamLayout ActorLayout(const ActorConfig& config, const std::string& prefix = "");

extern template class ObsEncoder<float>;
extern template class ObsEncoder<double>;
extern template class ActorNet<float>;
extern template class ActorNet<double>;
extern template class QNet<float>;
extern template class QNet<double>;

}  // namespace cemrrl::nn
