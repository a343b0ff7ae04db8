// Adam with PyTorch semantics (torch.optim.Adam, amsgrad off, no weight decay):
//   m <- b1 m + (1 - b1) g;  v <- b2 v + (1 - b2) g^2;  t <- t + 1
//   theta <- theta - (lr / (1 - b1^t)) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)
// on the flat arrays of a ParamBuffer, with a learning rate given at every step (schedules).
#pragma once

#include <cstdint>

#include "cemrrl/nn/param_buffer.h"
#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

struct AdamConfig {
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  // Global-norm gradient clipping (torch.nn.utils.clip_grad_norm_): grads are scaled by
  // max_grad_norm / ||g|| when ||g|| exceeds it. <= 0 means off (the default).
  double max_grad_norm = 0.0;
};

template <typename T>
class Adam {
 public:
  Adam() = default;
  // State for `size` parameters, zero moments, step 0.
  explicit Adam(int64_t size, AdamConfig config = {});

  // One update of p->values() from p->grads() (grads are not zeroed; clipping, if on,
  // rescales them in place). Returns the global gradient L2 norm before clipping.
  T Step(ParamBuffer<T>* p, double lr);
  // Same on raw flat arrays, e.g. a learned log temperature (sizes must match the state).
  T Step(Eigen::Ref<Vector<T>> params, Eigen::Ref<Vector<T>> grads, double lr);

  const AdamConfig& config() const { return config_; }
  // Optimizer state for checkpoints: first / second moments and the step count t.
  Vector<T>& m() { return m_; }
  const Vector<T>& m() const { return m_; }
  Vector<T>& v() { return v_; }
  const Vector<T>& v() const { return v_; }
  int64_t step() const { return step_; }
  void set_step(int64_t step) { step_ = step; }

 private:
  AdamConfig config_;
  Vector<T> m_;
  Vector<T> v_;
  int64_t step_ = 0;
};

// Global L2 norm of a gradient array; ClipGradNorm scales g to norm <= max_norm and returns
// the norm before clipping.
template <typename T>
T GradNorm(const Eigen::Ref<const Vector<T>>& g);
template <typename T>
T ClipGradNorm(double max_norm, Eigen::Ref<Vector<T>> g);

extern template class Adam<float>;
extern template class Adam<double>;

}  // namespace cemrrl::nn
