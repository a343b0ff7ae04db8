// AttentionEncoder: parameter declaration and initialisation in a ParamBuffer, and the
// glue between the public API and the kernels (attention_kernels.cc).
#include "cemrrl/nn/attention.h"

#include <cmath>
#include <utility>

#include "attention_kernels.h"
#include "cemrrl/base/check.h"

namespace cemrrl::nn {

using attention_internal::BlockMaps;
using attention_internal::LinearMaps;
using attention_internal::NormMaps;
using attention_internal::Workspace;

template <typename T>
AttentionCache<T>::AttentionCache() : ws_(std::make_unique<Workspace<T>>()) {}
template <typename T>
AttentionCache<T>::~AttentionCache() = default;
template <typename T>
AttentionCache<T>::AttentionCache(AttentionCache&&) noexcept = default;
template <typename T>
AttentionCache<T>& AttentionCache<T>::operator=(AttentionCache&&) noexcept = default;
template <typename T>
int AttentionCache<T>::capacity() const {
  return ws_->capacity;
}
template <typename T>
int64_t AttentionCache<T>::allocated_scalars() const {
  const Workspace<T>& w = *ws_;
  int64_t total = static_cast<int64_t>(w.probs.size() + w.dscore.size());
  for (const Matrix<T>* m : {&w.x, &w.e, &w.qkv, &w.o, &w.u, &w.xhat1, &w.h1, &w.f1, &w.xhat2,
                             &w.dh, &w.du, &w.df1, &w.dqkv, &w.de, &w.dord}) {
    total += m->size();
  }
  for (const RowVector<T>* v : {&w.rstd1, &w.rstd2}) total += v->size();
  return total;
}

namespace {

template <typename T>
MatrixMap<T> NoGrad() {
  return MatrixMap<T>(nullptr, 0, 0);
}

// Forward-only views (grads empty) or full views when `grads` is given.
template <typename T>
LinearMaps<T> MapLinear(const ParamBuffer<T>& p, ParamBuffer<T>* grads, const Linear<T>& l) {
  const int w = l.weight_index();
  const int b = l.bias_index();
  return {p.value(w), p.value(b), grads ? grads->grad(w) : NoGrad<T>(),
          grads ? grads->grad(b) : NoGrad<T>()};
}

template <typename T>
NormMaps<T> MapNorm(const ParamBuffer<T>& p, ParamBuffer<T>* grads, const std::string& name) {
  const int g = p.layout().Find(name + ".gain");
  const int b = p.layout().Find(name + ".bias");
  CEMRRL_CHECK_MSG(g >= 0 && b >= 0, "LayerNorm %s not in the layout", name.c_str());
  return {p.value(g), p.value(b), grads ? grads->grad(g) : NoGrad<T>(),
          grads ? grads->grad(b) : NoGrad<T>()};
}

// Xavier/Glorot uniform, U(±sqrt(6 / (fan_in + fan_out))), as nn.MultiheadAttention's in_proj.
template <typename T>
void XavierUniform(Rng* rng, MatrixMap<T> w) {
  const double bound = std::sqrt(6.0 / static_cast<double>(w.rows() + w.cols()));
  for (Eigen::Index j = 0; j < w.cols(); ++j) {
    for (Eigen::Index i = 0; i < w.rows(); ++i) w(i, j) = static_cast<T>(rng->Uniform(-bound, bound));
  }
}

}  // namespace

template <typename T>
AttentionEncoder<T>::AttentionEncoder(ParamLayout* layout, const std::string& prefix,
                                      AttentionShape shape)
    : shape_(shape), prefix_(prefix) {
  const int d = shape.model_dim;
  CEMRRL_CHECK_MSG(shape.in_dim > 0 && d > 0 && shape.heads > 0 && d % shape.heads == 0 &&
                       shape.ffn_dim > 0,
                   "attention shape in=%d d=%d heads=%d ffn=%d", shape.in_dim, d, shape.heads,
                   shape.ffn_dim);
  embed_ = Linear<T>(layout, prefix + ".embed", shape.in_dim, d);
  in_proj_ = Linear<T>(layout, prefix + ".attn.in_proj", d, 3 * d);
  out_proj_ = Linear<T>(layout, prefix + ".attn.out_proj", d, d);
  norm1_ = LayerNorm<T>(layout, prefix + ".norm1", d);
  ffn1_ = Linear<T>(layout, prefix + ".ffn1", d, shape.ffn_dim);
  ffn2_ = Linear<T>(layout, prefix + ".ffn2", shape.ffn_dim, d);
  norm2_ = LayerNorm<T>(layout, prefix + ".norm2", d);
  layout->AddTag("AttentionEncoder(heads=" + std::to_string(shape.heads) + ",post_norm,mean)");
}

template <typename T>
void AttentionEncoder<T>::Init(ParamBuffer<T>* p, Rng* rng) const {
  embed_.InitDefault(p, rng);
  XavierUniform<T>(rng, p->value(in_proj_.weight_index()));
  p->value(in_proj_.bias_index()).setZero();
  out_proj_.InitDefault(p, rng);
  p->value(out_proj_.bias_index()).setZero();
  norm1_.Init(p);
  ffn1_.InitDefault(p, rng);
  ffn2_.InitDefault(p, rng);
  norm2_.Init(p);
}

template <typename T>
BlockMaps<T> AttentionEncoder<T>::Maps(const ParamBuffer<T>& p, ParamBuffer<T>* grads) const {
  return {MapLinear(p, grads, embed_),    MapLinear(p, grads, in_proj_),
          MapLinear(p, grads, out_proj_), MapNorm(p, grads, prefix_ + ".norm1"),
          MapLinear(p, grads, ffn1_),     MapLinear(p, grads, ffn2_),
          MapNorm(p, grads, prefix_ + ".norm2")};
}

template <typename T>
void AttentionEncoder<T>::Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& x, int rows,
                                  Matrix<T>* y, AttentionCache<T>* cache) const {
  CEMRRL_CHECK_MSG(rows >= 1 && x.cols() % rows == 0 && x.rows() == shape_.in_dim,
                   "attention input [%d, %d] with %d rows per sample, in_dim %d",
                   static_cast<int>(x.rows()), static_cast<int>(x.cols()), rows, shape_.in_dim);
  const int n = static_cast<int>(x.cols());
  attention_internal::Reserve<T>(n, rows, shape_.in_dim, shape_.model_dim, shape_.ffn_dim,
                                 shape_.heads, cache->workspace());
  y->resize(shape_.model_dim, n / rows);
  attention_internal::BlockForward<T>(Maps(p, nullptr), shape_.heads, x, rows,
                                      cache->workspace(), *y);
}

template <typename T>
void AttentionEncoder<T>::Backward(ParamBuffer<T>* p, AttentionCache<T>* cache,
                                   const ConstMatrixRef<T>& dy, Matrix<T>* dx,
                                   GradMode mode) const {
  Workspace<T>* ws = cache->workspace();
  CEMRRL_CHECK_MSG(ws->n > 0 && dy.rows() == shape_.model_dim && dy.cols() * ws->rows == ws->n,
                   "attention backward dy [%d, %d] after a forward of %d columns",
                   static_cast<int>(dy.rows()), static_cast<int>(dy.cols()), ws->n);
  Matrix<T> none;
  Matrix<T>* dx_out = &none;
  if (WantInputGrad(mode)) {
    CEMRRL_CHECK(dx != nullptr);
    dx->resize(shape_.in_dim, ws->n);
    dx_out = dx;
  }
  BlockMaps<T> maps = Maps(std::as_const(*p), p);
  attention_internal::BlockBackward<T>(maps, shape_.heads, WantParamGrads(mode), dy, ws, *dx_out);
}

template <typename T>
double AttentionEncoder<T>::ForwardFlops(int batch, int rows) const {
  const double n = static_cast<double>(batch) * rows;
  const double d = shape_.model_dim;
  const double f = shape_.ffn_dim;
  const double gemm = 2.0 * n * (shape_.in_dim * d + 3 * d * d + d * d + 2 * d * f);
  const double attend = 2.0 * batch * 2.0 * rows * rows * d;  // scores and P V over all heads
  return gemm + attend;
}

template class AttentionCache<float>;
template class AttentionCache<double>;
template class AttentionEncoder<float>;
template class AttentionEncoder<double>;

}  // namespace cemrrl::nn
