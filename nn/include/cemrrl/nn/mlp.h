// Multi-layer perceptron: per hidden layer Linear -> [LayerNorm] -> activation, then a final
// Linear with no activation. Covers the actor and critic trunks (ReLU) and the paper's RND /
// embedding / inverse-dynamics nets (Linear -> LayerNorm -> LeakyReLU).
#pragma once

#include <string>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/nn/activation.h"
#include "cemrrl/nn/layer_norm.h"
#include "cemrrl/nn/linear.h"
#include "cemrrl/nn/param_buffer.h"

namespace cemrrl::nn {

struct MlpConfig {
  std::vector<int> sizes;  // {in, hidden..., out}; at least {in, out}
  Activation activation = Activation::kRelu;
  bool layer_norm = false;  // LayerNorm before each hidden activation
};

// Per-forward state for backward; reuse one per batch in flight (no reallocation when the
// batch size is unchanged).
template <typename T>
struct MlpCache {
  Matrix<T> input;                    // copy of the forward input x
  std::vector<Matrix<T>> hidden;      // hidden[k]: output of hidden layer k (post-activation)
  std::vector<LayerNormCache<T>> ln;  // when layer_norm
  Matrix<T> output;                   // [out, batch]
  Matrix<T> scratch_a, scratch_b;     // backward ping-pong buffers
};

template <typename T>
class Mlp {
 public:
  Mlp() = default;
  // Declares "<prefix>.l<k>.{weight,bias}" and "<prefix>.ln<k>.{gain,bias}" into layout.
  Mlp(ParamLayout* layout, const std::string& prefix, MlpConfig config);

  const MlpConfig& config() const { return config_; }
  int in() const { return config_.sizes.front(); }
  int out() const { return config_.sizes.back(); }
  int num_linear() const { return static_cast<int>(linear_.size()); }
  const Linear<T>& linear(int k) const { return linear_.at(k); }

  // PyTorch-default Linear init, LayerNorm gain 1 / bias 0; draws from rng layer by layer.
  void InitDefault(ParamBuffer<T>* p, Rng* rng) const;
  // Orthogonal weights (hidden_gain for hidden layers, output_gain for the last), zero biases.
  void InitOrthogonal(ParamBuffer<T>* p, Rng* rng, double hidden_gain, double output_gain) const;

  // Forward for x [in, batch]; returns cache->output [out, batch].
  const Matrix<T>& Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& x,
                           MlpCache<T>* cache) const;
  // Backward of the last Forward stored in cache, from dy = dL/d output [out, batch].
  // Accumulates parameter grads into p->grads() (unless kInputOnly) and sets *dx = dL/dx
  // [in, batch] (unless kParamsOnly; dx may then be null).
  void Backward(ParamBuffer<T>* p, MlpCache<T>* cache, const ConstMatrixRef<T>& dy, Matrix<T>* dx,
                GradMode mode = GradMode::kParamsAndInput) const;

  // Multiply-add FLOPs (2 per MAC) of the Linear layers of one forward at this batch size.
  double ForwardFlops(int batch) const;

 private:
  MlpConfig config_;
  std::vector<Linear<T>> linear_;
  std::vector<LayerNorm<T>> norm_;
};

extern template class Mlp<float>;
extern template class Mlp<double>;

}  // namespace cemrrl::nn
