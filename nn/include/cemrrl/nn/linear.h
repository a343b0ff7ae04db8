// Fully connected layer y = W x + b on [features, batch] matrices. W is [out, in] (like
// PyTorch), b is [out, 1]; both live in a ParamBuffer. The layer is stateless: backward
// takes the forward input x again (callers keep their activations), so one layer can be
// applied to several batches before the backward passes.
#pragma once

#include <string>

#include "cemrrl/base/rng.h"
#include "cemrrl/nn/param_buffer.h"
#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

template <typename T>
class Linear {
 public:
  Linear() = default;
  // Declares "<prefix>.weight" [out, in] and "<prefix>.bias" [out, 1] (kind "Linear").
  Linear(ParamLayout* layout, const std::string& prefix, int in, int out);

  int in() const { return in_; }
  int out() const { return out_; }
  int weight_index() const { return w_; }
  int bias_index() const { return b_; }

  // PyTorch default: W and b ~ U(-1/sqrt(in), 1/sqrt(in)), drawn from rng in order.
  void InitDefault(ParamBuffer<T>* p, Rng* rng) const;
  // Orthogonal W (Householder QR of a Gaussian matrix, sign-fixed) times gain; b = 0.
  // out >= in gives W^T W = gain^2 I, out < in gives W W^T = gain^2 I.
  void InitOrthogonal(ParamBuffer<T>* p, double gain, Rng* rng) const;

  // y [out, batch] = W x + b for x [in, batch]; y is resized (no reallocation when the
  // shape is unchanged).
  void Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& x, Matrix<T>* y) const;
  // Accumulates dW += dy x^T, db += sum_batch dy into p->grads() (unless kInputOnly) and
  // sets *dx = W^T dy (unless kParamsOnly; dx may then be null).
  void Backward(ParamBuffer<T>* p, const ConstMatrixRef<T>& x, const ConstMatrixRef<T>& dy,
                Matrix<T>* dx, GradMode mode = GradMode::kParamsAndInput) const;

 private:
  int in_ = 0;
  int out_ = 0;
  int w_ = -1;
  int b_ = -1;
};

// Fills m with an orthogonal matrix times gain (see Linear::InitOrthogonal).
template <typename T>
void OrthogonalFill(double gain, Rng* rng, MatrixMap<T> m);

extern template class Linear<float>;
extern template class Linear<double>;

}  // namespace cemrrl::nn
