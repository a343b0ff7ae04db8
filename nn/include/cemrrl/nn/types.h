// Matrix conventions of cemrrl_nn.
//
// Layout choice: activations are Eigen's native column-major matrices of shape
// [features, batch] — one sample per column (equivalent to a row-major [batch, features]).
// A sample is contiguous (batch 1 is a plain vector) and a Linear layer is y = W x + b with
// W stored [out, in] like PyTorch, so the forward, dW and dx products are single GEMMs in
// Eigen's fastest (col-major) form.
#pragma once

#include <Eigen/Core>
#include <type_traits>

namespace cemrrl::nn {

// [rows, cols] column-major; activations are [features, batch].
template <typename T>
using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
template <typename T>
using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;
// [1, batch], e.g. per-sample losses or log-probs.
template <typename T>
using RowVector = Eigen::Matrix<T, 1, Eigen::Dynamic>;

// Views into a ParamBuffer (see param_buffer.h).
template <typename T>
using MatrixMap = Eigen::Map<Matrix<T>>;
template <typename T>
using ConstMatrixMap = Eigen::Map<const Matrix<T>>;
template <typename T>
using VectorMap = Eigen::Map<Vector<T>>;
template <typename T>
using ConstVectorMap = Eigen::Map<const Vector<T>>;

// Read-only input: accepts a matrix, any block of one with unit inner stride, or a Map
// without copying (other expressions are evaluated into a temporary).
template <typename T>
using ConstMatrixRef = Eigen::Ref<const Matrix<T>>;

// The same, in a non-deduced context: free function templates take inputs as In<T> so that
// T is deduced from their output argument (Matrix<T>*) and any matrix expression converts;
// spell T out (e.g. MseLoss<float>(...)) when the output is nullptr.
template <typename T>
using In = std::type_identity_t<ConstMatrixRef<T>>;
template <typename T>
using RowIn = std::type_identity_t<Eigen::Ref<const RowVector<T>>>;

// Which gradients a Backward call computes. kInputOnly serves the actor's dQ/da path
// (critic parameters untouched); kParamsOnly skips the first layer's input gradient.
enum class GradMode { kParamsAndInput, kParamsOnly, kInputOnly };

inline bool WantParamGrads(GradMode m) { return m != GradMode::kInputOnly; }
inline bool WantInputGrad(GradMode m) { return m != GradMode::kParamsOnly; }

// Eigen's thread count for large products (single-threaded by default; only has an
// effect when Eigen is built with OpenMP). n <= 0 means 1.
void SetNumThreads(int n);
int NumThreads();

}  // namespace cemrrl::nn
