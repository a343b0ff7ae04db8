// Private kernels of the attention encoder (attention.h has the equations): forward and
// backward of one post-norm transformer block on column-major [features, N = B·R]
// activations (cemrrl_nn's layout); columns b·R .. b·R + R − 1 are the rows of sample b.
// Parameters arrive as maps into a ParamBuffer, so the kernels do not own storage.
#pragma once

#include "cemrrl/nn/types.h"

namespace cemrrl::nn::attention_internal {

// Columns [0, n) of a capacity-sized workspace matrix (contiguous).
template <typename T>
using Cols = Eigen::Ref<Matrix<T>>;
template <typename T>
using ConstCols = Eigen::Ref<const Matrix<T>>;

// y = W x + b with W [out, in] and b [out, 1]; gradients side by side (empty maps in a
// forward-only view).
template <typename T>
struct LinearMaps {
  ConstMatrixMap<T> w, b;
  MatrixMap<T> dw, db;
};

// LayerNorm affine part: h = x̂ ⊙ gain + bias, both [features, 1].
template <typename T>
struct NormMaps {
  ConstMatrixMap<T> gain, bias;
  MatrixMap<T> dgain, dbias;
};

template <typename T>
struct BlockMaps {
  LinearMaps<T> embed;  // D_in → d
  LinearMaps<T> qkv;    // d → 3d: output rows [0,d) Q, [d,2d) K, [2d,3d) V
  LinearMaps<T> out;    // d → d, output projection of the concatenated heads
  NormMaps<T> norm1;
  LinearMaps<T> ffn1;   // d → f
  LinearMaps<T> ffn2;   // f → d
  NormMaps<T> norm2;
};

// Activations kept for backward plus backward scratch. Matrices are allocated with a
// column capacity and used through their first N columns, so N <= capacity never allocates.
template <typename T>
struct Workspace {
  int capacity = 0;  // columns allocated
  int n = 0;         // columns of the last forward (B·R)
  int rows = 0;      // R of the last forward
  int max_rows = 0;  // largest R seen (sizes the softmax buffers)
  Matrix<T> x, e, qkv, o, u, xhat1, h1, f1, xhat2;
  RowVector<T> rstd1, rstd2;
  // Softmax Pᵀ per (sample, head): R×R, column i = query i. Eigen storage for its fixed
  // alignment: the vectorised exp splits a block into scalar and SIMD parts by address,
  // and the two round differently in the last bit, so a malloc'd buffer would make runs
  // differ.
  Vector<T> probs;
  Matrix<T> dh, du, df1, dqkv, de, dord;  // backward scratch
  Vector<T> dscore;                       // R×R scratch reused per (sample, head)
};

// Grows ws to hold n = B·R columns of R-row samples; never shrinks.
template <typename T>
void Reserve(int n, int rows, int in_dim, int d, int f, int heads, Workspace<T>* ws);

// y [d, B] = mean over each sample's columns of the block output; fills ws for backward.
template <typename T>
void BlockForward(const BlockMaps<T>& p, int heads, const ConstCols<T>& x, int rows,
                  Workspace<T>* ws, Eigen::Ref<Matrix<T>> y);

// Accumulates parameter gradients into p's d* maps when want_params; writes dx [D_in, N]
// when it has columns. Uses ws as scratch.
template <typename T>
void BlockBackward(BlockMaps<T>& p, int heads, bool want_params, const ConstCols<T>& dy,
                   Workspace<T>* ws, Eigen::Ref<Matrix<T>> dx);

}  // namespace cemrrl::nn::attention_internal
