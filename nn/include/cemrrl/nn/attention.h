// Attention encoder of the -Att policies and critics (docs/behaviour.md §5.7): a set of R rows per sample
// (other agents) → one d-vector per sample, invariant to the order of the rows. One
// post-norm transformer block; per sample with rows x_1..x_R (each D_in wide):
//   E   = ReLU(We x + be)                                  per row, D_in → d (64)
//   Q,K,V = Wq E + bq, Wk E + bk, Wv E + bv                 d → d each (one [3d, d] block)
//   O_h = V_h softmax(K_hᵀ Q_h / sqrt(d/H))                 H = 4 heads of d/H = 16
//   H1  = LayerNorm1(E + Wo O + bo)                         residual + LayerNorm
//   H2  = LayerNorm2(H1 + W2 ReLU(W1 H1 + b1) + b2)         FFN d → f (256) → d, residual + LN
//   y   = (1/R) Σ_rows H2                                   mean over rows
// The caller concatenates y with the robot's self part and feeds an MLP head.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "cemrrl/base/rng.h"
#include "cemrrl/nn/layer_norm.h"
#include "cemrrl/nn/linear.h"
#include "cemrrl/nn/param_buffer.h"
#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

namespace attention_internal {
template <typename T>
struct Workspace;
template <typename T>
struct BlockMaps;
}  // namespace attention_internal

struct AttentionShape {
  int in_dim = 10;     // D_in: one observation row (docs/behaviour.md §4: 7 + 3 values)
  int model_dim = 64;  // d
  int heads = 4;       // H; model_dim % heads == 0
  int ffn_dim = 256;   // f
};

// Activations of one forward call, kept for backward, and all scratch. Buffers grow to the
// largest B·R and the largest R seen and are reused: a later call with B·R and R both
// within those maxima never allocates (y and dx are the caller's, resized to [·, B]).
// One cache per batch in flight; not shareable between threads.
template <typename T>
class AttentionCache {
 public:
  AttentionCache();
  ~AttentionCache();
  AttentionCache(AttentionCache&&) noexcept;
  AttentionCache& operator=(AttentionCache&&) noexcept;

  int capacity() const;  // columns (B·R) the buffers hold without reallocating
  int64_t allocated_scalars() const;  // total size of all buffers (grows only on reallocation)
  attention_internal::Workspace<T>* workspace() { return ws_.get(); }

 private:
  std::unique_ptr<attention_internal::Workspace<T>> ws_;
};

template <typename T>
class AttentionEncoder {
 public:
  AttentionEncoder() = default;
  // Declares "<prefix>.embed", "<prefix>.attn.in_proj" (Q,K,V stacked, [3d, d]),
  // "<prefix>.attn.out_proj", "<prefix>.norm1", "<prefix>.ffn1", "<prefix>.ffn2",
  // "<prefix>.norm2" (.weight/.bias, .gain/.bias) plus a tag with the head count.
  // CHECKs model_dim % heads == 0.
  AttentionEncoder(ParamLayout* layout, const std::string& prefix, AttentionShape shape);

  const AttentionShape& shape() const { return shape_; }
  int out_dim() const { return shape_.model_dim; }

  // PyTorch defaults: embed/FFN/out_proj weights U(±1/sqrt(in)); in_proj Xavier-uniform;
  // in_proj and out_proj biases 0 (nn.MultiheadAttention); LayerNorm gain 1, bias 0.
  // Deterministic in rng.
  void Init(ParamBuffer<T>* p, Rng* rng) const;

  // x [D_in, B·R]: columns b·R .. b·R + R − 1 are the R rows of sample b. Sets y to
  // [d, B] (resized) and fills the cache. CHECKs rows >= 1 and x.cols() % rows == 0.
  void Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& x, int rows, Matrix<T>* y,
               AttentionCache<T>* cache) const;
  // dy [d, B] for the last Forward on `cache`. Accumulates parameter gradients into
  // p->grads() (unless kInputOnly) and sets *dx [D_in, B·R] (unless kParamsOnly; dx may
  // then be null). Reads the forward activations and writes only scratch, so it may be
  // called several times per Forward (e.g. different dy or modes).
  void Backward(ParamBuffer<T>* p, AttentionCache<T>* cache, const ConstMatrixRef<T>& dy,
                Matrix<T>* dx, GradMode mode = GradMode::kParamsAndInput) const;

  // Multiply-adds ×2 of one forward pass over B samples of R rows (for GFLOP/s).
  double ForwardFlops(int batch, int rows) const;

 private:
  // Value views, plus gradient views when grads != nullptr.
  attention_internal::BlockMaps<T> Maps(const ParamBuffer<T>& p, ParamBuffer<T>* grads) const;

  AttentionShape shape_;
  std::string prefix_;
  Linear<T> embed_, in_proj_, out_proj_, ffn1_, ffn2_;
  LayerNorm<T> norm1_, norm2_;
};

extern template class AttentionCache<float>;
extern template class AttentionCache<double>;
extern template class AttentionEncoder<float>;
extern template class AttentionEncoder<double>;

}  // namespace cemrrl::nn
