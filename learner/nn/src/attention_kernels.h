// Private kernels of the attention encoder (attention.h): forward and backward of one
// post-norm transformer block on [N = B·R, width] column-major activations, batch rows
// sample-major (rows b·R .. b·R + R − 1 are sample b). Parameters arrive as Eigen maps so
// the kernels do not care where the storage lives (the ParamBuffer in attention.cc).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <vector>

#include "cemrrl/base/check.h"

namespace cemrrl::nn::attention_internal {

template <typename S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S>
using MatMap = Eigen::Map<Mat<S>>;
template <typename S>
using VecMap = Eigen::Map<Vec<S>>;
// Top rows of a capacity-sized workspace matrix (outer stride = capacity).
template <typename S>
using Rows = Eigen::Ref<Mat<S>, 0, Eigen::OuterStride<>>;
template <typename S>
using CRows = Eigen::Ref<const Mat<S>, 0, Eigen::OuterStride<>>;

// y = x Wᵀ + b with W [out, in] (PyTorch layout); value and gradient side by side.
template <typename S>
struct LinearMaps {
  MatMap<S> w, dw;
  VecMap<S> b, db;
};

// LayerNorm affine part: h = x̂ ⊙ γ + β.
template <typename S>
struct NormMaps {
  VecMap<S> gamma, dgamma, beta, dbeta;
};

template <typename S>
struct BlockMaps {
  LinearMaps<S> embed;  // D_in → d
  LinearMaps<S> qkv;    // d → 3d: rows [0,d) Q, [d,2d) K, [2d,3d) V
  LinearMaps<S> out;    // d → d, output projection of the heads
  NormMaps<S> norm1;
  LinearMaps<S> ffn1;   // d → f
  LinearMaps<S> ffn2;   // f → d
  NormMaps<S> norm2;
};

// Activations kept for backward, plus backward scratch. Matrices are allocated with a
// row capacity and used through their top N rows, so a smaller or equal N never allocates.
template <typename S>
struct Workspace {
  int capacity = 0;         // rows allocated
  int score_capacity = 0;   // entries allocated in `probs`
  Mat<S> x, e, qkv, o, u, xhat1, h1, f1, xhat2, h2;
  Vec<S> rstd1, rstd2;
  std::vector<S> probs;     // softmax P per (sample, head), R×R column-major each
  Mat<S> dh, du, df1, dqkv, de, dord;  // backward scratch
  Vec<S> row_a, row_b;      // per-row statistics scratch (capacity rows)
  std::vector<S> dscore;    // R×R scratch, reused per (sample, head)
};

// Grows the workspace to hold n = B·R rows of R-row samples; never shrinks.
template <typename S>
void Reserve(int n, int rows, int in_dim, int d, int f, int heads, Workspace<S>* ws);

template <typename S>
void BlockForward(const BlockMaps<S>& p, int heads, const CRows<S>& x, int rows,
                  Workspace<S>* ws, Eigen::Ref<Mat<S>> y);

// Accumulates parameter gradients into the maps' d* members; writes dx (if non-empty).
template <typename S>
void BlockBackward(BlockMaps<S>& p, int heads, int rows, const Eigen::Ref<const Mat<S>>& dy,
                   Workspace<S>* ws, Eigen::Ref<Mat<S>> dx);

}  // namespace cemrrl::nn::attention_internal
