// Forward/backward maths of the post-norm transformer block (attention.h has the equations).
// The projections and the FFN are single GEMMs over all B·R columns. Everything between
// them runs column by column while a column is in L1: LayerNorm, ReLU masks and bias
// gradients are fused into single passes, and the attention of one sample (R×R scores per
// head) runs on fixed-size head columns without touching Eigen's GEMM path, whose set-up
// cost dominates at R = 7–11.
#include "attention_kernels.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cemrrl/base/check.h"
#include "cemrrl/nn/layer_norm.h"

// GCC 12 reports its own AVX-512 reduction intrinsics (_mm512_extractf64x4_pd, inlined
// from Eigen's 64-wide double sums below) as reading an uninitialised value; a false
// positive like the -Wmaybe-uninitialized one the top-level CMakeLists disables.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif

namespace cemrrl::nn::attention_internal {
namespace {

template <typename T>
Cols<T> Left(Matrix<T>& m, int n) {
  return m.leftCols(n);
}

template <typename T>
void GrowCols(Matrix<T>* m, int rows, int cols) {
  if (m->cols() < cols || m->rows() != rows) m->resize(rows, cols);
}

// A length-kSize column segment starting at p (kSize may be Eigen::Dynamic, then `size`).
// Fixed sizes let Eigen unroll a 16- or 64-float column into whole SIMD registers.
template <int kSize, typename T>
Eigen::Map<Eigen::Matrix<T, kSize, 1>> Seg(T* p, int size) {
  return Eigen::Map<Eigen::Matrix<T, kSize, 1>>(p, size);
}
template <int kSize, typename T>
Eigen::Map<const Eigen::Matrix<T, kSize, 1>> Seg(const T* p, int size) {
  return Eigen::Map<const Eigen::Matrix<T, kSize, 1>>(p, size);
}

// y = W x + b over all columns at once (one GEMM). Starting from b (plus the residual)
// and accumulating saves the zero-fill Eigen does before an assigning GEMM.
template <typename T>
void LinearForward(const LinearMaps<T>& l, const ConstCols<T>& x, Cols<T> y) {
  y.colwise() = l.b.col(0);
  y.noalias() += l.w * x;
}
template <typename T>
void LinearForwardResidual(const LinearMaps<T>& l, const ConstCols<T>& x,
                           const ConstCols<T>& residual, Cols<T> y) {
  y = residual.colwise() + l.b.col(0);
  y.noalias() += l.w * x;
}

// dW += dy xᵀ (when want_params; db is the caller's, fused into an earlier pass).
template <typename T>
void WeightGrad(LinearMaps<T>& l, bool want_params, const ConstCols<T>& x,
                const ConstCols<T>& dy) {
  if (want_params) l.dw.noalias() += dy * x.transpose();
}

// grad ⊙= [act > 0] per column (ReLU backward); db += Σ_columns grad when want_params.
template <typename T>
void ReluBackward(const ConstCols<T>& act, bool want_params, Cols<T> grad, MatrixMap<T> db) {
  for (Eigen::Index j = 0; j < grad.cols(); ++j) {
    grad.col(j) = (act.col(j).array() > T(0)).select(grad.col(j), T(0));
    if (want_params) db.col(0) += grad.col(j);
  }
}

// Per column: x̂ = (u − mean) · rstd, rstd = 1/sqrt(var + eps) (biased var), h = x̂ ⊙ gain + bias.
template <int kD, typename T>
void NormForward(const NormMaps<T>& p, const ConstCols<T>& u, Cols<T> xhat,
                 Eigen::Ref<RowVector<T>> rstd, Cols<T> h) {
  const int d = static_cast<int>(u.rows());
  const T inv_width = T(1) / static_cast<T>(d);
  const auto gain = Seg<kD>(p.gain.data(), d);
  const auto bias = Seg<kD>(p.bias.data(), d);
  for (Eigen::Index j = 0; j < u.cols(); ++j) {
    const auto uj = Seg<kD>(u.col(j).data(), d);
    auto xj = Seg<kD>(xhat.col(j).data(), d);
    xj = uj.array() - uj.sum() * inv_width;
    const T rs = T(1) / std::sqrt(xj.squaredNorm() * inv_width + static_cast<T>(kLayerNormEps));
    rstd(j) = rs;
    xj *= rs;
    Seg<kD>(h.col(j).data(), d) = gain.cwiseProduct(xj) + bias;
  }
}

// LayerNorm 2 followed by the mean over each sample's rows: only x̂ and rstd are kept for
// backward, and y_b = gain ⊙ mean_rows(x̂) + bias never materialises H2.
template <int kD, typename T>
void NormMeanForward(const NormMaps<T>& p, const ConstCols<T>& u, int rows, Cols<T> xhat,
                     Eigen::Ref<RowVector<T>> rstd, Eigen::Ref<Matrix<T>> y) {
  const int d = static_cast<int>(u.rows());
  const T inv_width = T(1) / static_cast<T>(d);
  const T inv_rows = T(1) / static_cast<T>(rows);
  const auto gain = Seg<kD>(p.gain.data(), d);
  const auto bias = Seg<kD>(p.bias.data(), d);
  for (Eigen::Index b = 0; b < y.cols(); ++b) {
    auto yb = Seg<kD>(y.col(b).data(), d);
    yb.setZero();
    for (Eigen::Index j = b * rows; j < (b + 1) * rows; ++j) {
      const auto uj = Seg<kD>(u.col(j).data(), d);
      auto xj = Seg<kD>(xhat.col(j).data(), d);
      xj = uj.array() - uj.sum() * inv_width;
      const T rs = T(1) / std::sqrt(xj.squaredNorm() * inv_width + static_cast<T>(kLayerNormEps));
      rstd(j) = rs;
      xj *= rs;
      yb += xj;
    }
    yb = gain.cwiseProduct(yb) * inv_rows + bias;
  }
}

// LayerNorm backward for column j with upstream gradient dh_j:
//   du_j = rstd_j (g − mean(g) − x̂_j mean(g ⊙ x̂_j)), g = gain ⊙ dh_j;
// accumulates d gain += dh_j ⊙ x̂_j, d bias += dh_j and, for the Linear whose output fed
// the norm, d b_prev += du_j (when want_params).
template <int kD, typename T, typename DhCol>
void NormBackwardCol(const NormMaps<T>& p, bool want_params, const DhCol& dh_j, const T* xhat_j,
                     T rstd_j, T* du_j, MatrixMap<T>& dgain, MatrixMap<T>& dbias,
                     MatrixMap<T>& db_prev) {
  const int d = static_cast<int>(p.gain.rows());
  const T inv_width = T(1) / static_cast<T>(d);
  const auto gain = Seg<kD>(p.gain.data(), d);
  const auto xj = Seg<kD>(xhat_j, d);
  auto du = Seg<kD>(du_j, d);
  du = gain.cwiseProduct(dh_j);  // g, in du's storage until du is known
  const T mean_g = du.sum() * inv_width;
  const T mean_gx = du.dot(xj) * inv_width;
  du = rstd_j * (du.array() - mean_g - xj.array() * mean_gx).matrix();
  if (want_params) {
    Seg<kD>(dgain.data(), d) += dh_j.cwiseProduct(xj);
    Seg<kD>(dbias.data(), d) += dh_j;
    Seg<kD>(db_prev.data(), d) += du;
  }
}

// Backward of NormMeanForward: dH2_j = dy_b / R for the R columns of sample b.
template <int kD, typename T>
void NormMeanBackward(NormMaps<T>& p, bool want_params, const ConstCols<T>& dy, int rows,
                      const ConstCols<T>& xhat, const Eigen::Ref<const RowVector<T>>& rstd,
                      Cols<T> du, MatrixMap<T> db_prev) {
  const int d = static_cast<int>(dy.rows());
  const T inv_rows = T(1) / static_cast<T>(rows);
  Eigen::Matrix<T, kD, 1> dh_b;  // on the stack for a fixed width
  dh_b.resize(d);
  for (Eigen::Index b = 0; b < dy.cols(); ++b) {
    dh_b = Seg<kD>(dy.col(b).data(), d) * inv_rows;
    for (Eigen::Index j = b * rows; j < (b + 1) * rows; ++j) {
      NormBackwardCol<kD>(p, want_params, dh_b, xhat.col(j).data(), rstd(j), du.col(j).data(),
                          p.dgain, p.dbias, db_prev);
    }
  }
}

template <int kD, typename T>
void NormBackward(NormMaps<T>& p, bool want_params, const ConstCols<T>& dh,
                  const ConstCols<T>& xhat, const Eigen::Ref<const RowVector<T>>& rstd,
                  Cols<T> du, MatrixMap<T> db_prev) {
  const int d = static_cast<int>(dh.rows());
  for (Eigen::Index j = 0; j < dh.cols(); ++j) {
    NormBackwardCol<kD>(p, want_params, Seg<kD>(dh.col(j).data(), d), xhat.col(j).data(),
                        rstd(j), du.col(j).data(), p.dgain, p.dbias, db_prev);
  }
}

// One sample's attention, all heads. Head h of row i is the contiguous segment
// rows [h·dh, (h+1)·dh) of column i (Q), shifted by d (K) and 2d (V) in qkv.
template <typename T>
struct SampleView {
  const T* qkv;  // column 0 of the sample in ws->qkv
  int ld;        // qkv column stride (3d)
  int d, dh;
  const T* q(int i, int h) const { return qkv + static_cast<Eigen::Index>(i) * ld + h * dh; }
  const T* k(int i, int h) const { return q(i, h) + d; }
  const T* v(int i, int h) const { return q(i, h) + 2 * d; }
};

template <typename T>
SampleView<T> ViewOf(const Workspace<T>& ws, int sample, int dh) {
  const int d = static_cast<int>(ws.o.rows());
  return {ws.qkv.data() + static_cast<Eigen::Index>(sample) * ws.rows * 3 * d, 3 * d, d, dh};
}

// out = Σ_k weight(k) · vec(k) over k < count: the R-term weighted sums of head columns in
// P·V and in its backward. With a fixed head width the sum stays in registers (the
// compiler cannot prove out aliases none of the inputs, so summing in place would store
// every term).
template <int kDh, typename T, typename Weight, typename Vec>
void WeightedSum(int count, int dh, const Weight& weight, const Vec& vec, T* out) {
  if constexpr (kDh == Eigen::Dynamic) {
    auto acc = Seg<kDh>(out, dh);
    acc = weight(0) * vec(0);
    for (int k = 1; k < count; ++k) acc += weight(k) * vec(k);
  } else {
    Eigen::Matrix<T, kDh, 1> acc = weight(0) * vec(0);
    for (int k = 1; k < count; ++k) acc += weight(k) * vec(k);
    Seg<kDh>(out, dh) = acc;
  }
}

// Per (sample, head), keys j × queries i: Pᵀ = softmax_j(K_hᵀ Q_h / sqrt(d_h)), O_h = V_h Pᵀ.
// Pᵀ of sample b, head h is the r×r block at probs + (b·H + h)·r², column i = query i.
template <int kDh, typename T>
void AttendForward(int heads, int first_sample, int end_sample, Workspace<T>* ws) {
  const int d = static_cast<int>(ws->o.rows());
  const int dh = d / heads;
  const int r = ws->rows;
  const T scale = T(1) / std::sqrt(static_cast<T>(dh));
  const int block = heads * r * r;
  for (int b = first_sample; b < end_sample; ++b) {
    const SampleView<T> s = ViewOf(*ws, b, dh);
    T* pt_sample = ws->probs.data() + static_cast<size_t>(b) * block;
    // Scores, max-shifted per query column for a stable exp. The R-long loops are plain
    // loops: Eigen's dynamic-size set-up per 7-element column costs more than the work.
    for (int h = 0; h < heads; ++h) {
      T* pt = pt_sample + h * r * r;
      for (int i = 0; i < r; ++i) {
        const auto qi = Seg<kDh>(s.q(i, h), dh);
        T* col = pt + i * r;
        T max_score = -std::numeric_limits<T>::infinity();
        for (int j = 0; j < r; ++j) {
          col[j] = scale * Seg<kDh>(s.k(j, h), dh).dot(qi);
          max_score = std::max(max_score, col[j]);
        }
        for (int j = 0; j < r; ++j) col[j] -= max_score;
      }
    }
    // One vectorised exp over all heads' scores of the sample, then normalise per column.
    Seg<Eigen::Dynamic>(pt_sample, block) = Seg<Eigen::Dynamic>(pt_sample, block).array().exp().matrix();
    for (int c = 0; c < heads * r; ++c) {
      T* col = pt_sample + c * r;
      T sum = 0;
      for (int j = 0; j < r; ++j) sum += col[j];
      const T inv_sum = T(1) / sum;
      for (int j = 0; j < r; ++j) col[j] *= inv_sum;
    }
    for (int h = 0; h < heads; ++h) {
      const T* pt = pt_sample + h * r * r;
      for (int i = 0; i < r; ++i) {
        WeightedSum<kDh>(
            r, dh, [&](int j) { return pt[i * r + j]; },
            [&](int j) { return Seg<kDh>(s.v(j, h), dh); }, ws->o.col(b * r + i).data() + h * dh);
      }
    }
  }
}

// Per (sample, head): dPᵀ = V_hᵀ dO_h, dV_h = dO_h P, dSᵀ = Pᵀ ⊙ (dPᵀ − colsum(Pᵀ ⊙ dPᵀ)),
// dQ_h = K_h dSᵀ / sqrt(d_h), dK_h = Q_h dS / sqrt(d_h).
template <int kDh, typename T>
void AttendBackward(int heads, Workspace<T>* ws) {
  const int d = static_cast<int>(ws->o.rows());
  const int dh = d / heads;
  const int r = ws->rows;
  const T scale = T(1) / std::sqrt(static_cast<T>(dh));
  T* ds = ws->dscore.data();  // r×r, column i = query i
  for (int b = 0; b < ws->n / r; ++b) {
    const SampleView<T> s = ViewOf(*ws, b, dh);
    const T* d_o = ws->dord.col(b * r).data();
    T* dq = ws->dqkv.col(b * r).data();
    const int ld = 3 * d;
    for (int h = 0; h < heads; ++h) {
      const T* pt = ws->probs.data() + (static_cast<size_t>(b) * heads + h) * r * r;
      auto d_o_of = [&](int i) { return Seg<kDh>(d_o + i * d + h * dh, dh); };
      // dPᵀ(j, i) = <v_j, dO_i>; then dSᵀ in place.
      for (int i = 0; i < r; ++i) {
        const auto doi = d_o_of(i);
        T col_dot = 0;
        for (int j = 0; j < r; ++j) {
          ds[i * r + j] = Seg<kDh>(s.v(j, h), dh).dot(doi);
          col_dot += pt[i * r + j] * ds[i * r + j];
        }
        for (int j = 0; j < r; ++j) ds[i * r + j] = pt[i * r + j] * (ds[i * r + j] - col_dot) * scale;
      }
      for (int j = 0; j < r; ++j) {
        // dV_j = Σ_i Pᵀ(j, i) dO_i;  dK_j = Σ_i dSᵀ(j, i) Q_i.
        WeightedSum<kDh>(
            r, dh, [&](int i) { return pt[i * r + j]; }, d_o_of, dq + j * ld + 2 * d + h * dh);
        WeightedSum<kDh>(
            r, dh, [&](int i) { return ds[i * r + j]; },
            [&](int i) { return Seg<kDh>(s.q(i, h), dh); }, dq + j * ld + d + h * dh);
      }
      for (int i = 0; i < r; ++i) {
        // dQ_i = Σ_j dSᵀ(j, i) K_j.
        WeightedSum<kDh>(
            r, dh, [&](int j) { return ds[i * r + j]; },
            [&](int j) { return Seg<kDh>(s.k(j, h), dh); }, dq + i * ld + h * dh);
      }
    }
  }
}

// Compile-time sizes for the default shape (d = 64, 4 heads of 16); any other runs the
// same code with run-time sizes.
template <typename T>
void AttendForwardAnySize(int heads, int first_sample, int end_sample, Workspace<T>* ws) {
  if (ws->o.rows() == 16 * heads) return AttendForward<16>(heads, first_sample, end_sample, ws);
  AttendForward<Eigen::Dynamic>(heads, first_sample, end_sample, ws);
}
template <typename T>
void AttendBackwardAnySize(int heads, Workspace<T>* ws) {
  if (ws->o.rows() == 16 * heads) return AttendBackward<16>(heads, ws);
  AttendBackward<Eigen::Dynamic>(heads, ws);
}

constexpr int kDefaultWidth = 64;
// ~450 columns: F1 (256 × 4 B per column) of a chunk is ~460 kB, half the 1 MB L2.
constexpr int kForwardChunkColumns = 448;

template <int kD, typename T>
void BlockForwardSized(const BlockMaps<T>& p, int heads, const ConstCols<T>& x, int rows,
                       Workspace<T>* ws, Eigen::Ref<Matrix<T>> y) {
  // The forward runs in chunks of samples small enough that each stage's output is still
  // in L2 when the next stage reads it (the critic's 768 × 7 columns of QKV alone are 4 MB).
  const int samples = ws->n / rows;
  const int chunk = std::max(1, kForwardChunkColumns / rows);
  for (int b0 = 0; b0 < samples; b0 += chunk) {
    const int b1 = std::min(samples, b0 + chunk);
    const int c0 = b0 * rows, nc = (b1 - b0) * rows;
    auto cols = [&](Matrix<T>& m) -> Cols<T> { return m.middleCols(c0, nc); };
    cols(ws->x) = x.middleCols(c0, nc);
    // E = ReLU(We x + be), per row of the set.
    LinearForward<T>(p.embed, cols(ws->x), cols(ws->e));
    cols(ws->e) = cols(ws->e).cwiseMax(T(0));
    // [Q; K; V] = Wqkv E + bqkv, then the heads.
    LinearForward<T>(p.qkv, cols(ws->e), cols(ws->qkv));
    AttendForwardAnySize<T>(heads, b0, b1, ws);
    // U1 = E + Wo O + bo; H1 = LN1(U1).
    LinearForwardResidual<T>(p.out, cols(ws->o), cols(ws->e), cols(ws->u));
    NormForward<kD, T>(p.norm1, cols(ws->u), cols(ws->xhat1), ws->rstd1.segment(c0, nc),
                       cols(ws->h1));
    // U2 = H1 + W2 ReLU(W1 H1 + b1) + b2; y_b = mean over the sample's rows of LN2(U2).
    LinearForward<T>(p.ffn1, cols(ws->h1), cols(ws->f1));
    cols(ws->f1) = cols(ws->f1).cwiseMax(T(0));
    LinearForwardResidual<T>(p.ffn2, cols(ws->f1), cols(ws->h1), cols(ws->u));
    NormMeanForward<kD, T>(p.norm2, cols(ws->u), rows, cols(ws->xhat2), ws->rstd2.segment(c0, nc),
                           y.middleCols(b0, b1 - b0));
  }
}

template <int kD, typename T>
void BlockBackwardSized(BlockMaps<T>& p, int heads, bool want_params, const ConstCols<T>& dy,
                        Workspace<T>* ws, Eigen::Ref<Matrix<T>> dx) {
  const int n = ws->n;
  const bool wp = want_params;
  // dU2 from dy through the mean and LN2 (accumulates d b2 too).
  NormMeanBackward<kD, T>(p.norm2, wp, dy, ws->rows, Left(ws->xhat2, n), ws->rstd2.head(n),
                       Left(ws->du, n), p.ffn2.db);
  // FFN: dF1 = (W2ᵀ dU2) ⊙ [F1 > 0]; dH1 = dU2 + W1ᵀ dF1.
  WeightGrad<T>(p.ffn2, wp, Left(ws->f1, n), Left(ws->du, n));
  Left(ws->df1, n).noalias() = p.ffn2.w.transpose() * Left(ws->du, n);
  ReluBackward<T>(Left(ws->f1, n), wp, Left(ws->df1, n), p.ffn1.db);
  WeightGrad<T>(p.ffn1, wp, Left(ws->h1, n), Left(ws->df1, n));
  Left(ws->dh, n) = Left(ws->du, n);  // the residual, then the GEMM accumulates onto it
  Left(ws->dh, n).noalias() += p.ffn1.w.transpose() * Left(ws->df1, n);
  NormBackward<kD, T>(p.norm1, wp, Left(ws->dh, n), Left(ws->xhat1, n), ws->rstd1.head(n),
                   Left(ws->du, n), p.out.db);
  // dU1 flows to the attention output and, through the residual, to E.
  WeightGrad<T>(p.out, wp, Left(ws->o, n), Left(ws->du, n));
  Left(ws->dord, n).noalias() = p.out.w.transpose() * Left(ws->du, n);
  AttendBackwardAnySize<T>(heads, ws);
  WeightGrad<T>(p.qkv, wp, Left(ws->e, n), Left(ws->dqkv, n));
  if (wp) p.qkv.db.col(0).noalias() += Left(ws->dqkv, n).rowwise().sum();
  Left(ws->de, n) = Left(ws->du, n);
  Left(ws->de, n).noalias() += p.qkv.w.transpose() * Left(ws->dqkv, n);
  ReluBackward<T>(Left(ws->e, n), wp, Left(ws->de, n), p.embed.db);
  // dX = Weᵀ dZe (skipped when dx has no columns).
  WeightGrad<T>(p.embed, wp, Left(ws->x, n), Left(ws->de, n));
  if (dx.cols() > 0) dx.noalias() = p.embed.w.transpose() * Left(ws->de, n);
}

}  // namespace

template <typename T>
void Reserve(int n, int rows, int in_dim, int d, int f, int heads, Workspace<T>* ws) {
  if (n > ws->capacity || ws->x.rows() != in_dim) {
    const int cap = std::max(n, ws->capacity);
    for (Matrix<T>* m : {&ws->e, &ws->o, &ws->u, &ws->xhat1, &ws->h1, &ws->xhat2, &ws->dh,
                         &ws->du, &ws->de, &ws->dord}) {
      GrowCols(m, d, cap);
    }
    GrowCols(&ws->x, in_dim, cap);
    GrowCols(&ws->qkv, 3 * d, cap);
    GrowCols(&ws->dqkv, 3 * d, cap);
    GrowCols(&ws->f1, f, cap);
    GrowCols(&ws->df1, f, cap);
    for (RowVector<T>* v : {&ws->rstd1, &ws->rstd2}) v->resize(cap);
    ws->capacity = cap;
  }
  // B·H·R² softmax entries <= capacity·H·max_rows, so any later call with B·R and R within
  // the maxima seen fits without allocating.
  ws->max_rows = std::max(ws->max_rows, rows);
  const Eigen::Index probs = static_cast<Eigen::Index>(ws->capacity) * heads * ws->max_rows;
  if (probs > ws->probs.size()) ws->probs.resize(probs);
  const Eigen::Index square = static_cast<Eigen::Index>(ws->max_rows) * ws->max_rows;
  if (square > ws->dscore.size()) ws->dscore.resize(square);
  ws->n = n;
  ws->rows = rows;
}

template <typename T>
void BlockForward(const BlockMaps<T>& p, int heads, const ConstCols<T>& x, int rows,
                  Workspace<T>* ws, Eigen::Ref<Matrix<T>> y) {
  CEMRRL_CHECK(x.cols() == ws->n && ws->rows == rows && y.cols() * rows == ws->n);
  if (ws->o.rows() == kDefaultWidth) return BlockForwardSized<kDefaultWidth>(p, heads, x, rows, ws, y);
  BlockForwardSized<Eigen::Dynamic>(p, heads, x, rows, ws, y);
}

template <typename T>
void BlockBackward(BlockMaps<T>& p, int heads, bool want_params, const ConstCols<T>& dy,
                   Workspace<T>* ws, Eigen::Ref<Matrix<T>> dx) {
  CEMRRL_CHECK(dy.cols() * ws->rows == ws->n);
  if (ws->o.rows() == kDefaultWidth) {
    return BlockBackwardSized<kDefaultWidth>(p, heads, want_params, dy, ws, dx);
  }
  BlockBackwardSized<Eigen::Dynamic>(p, heads, want_params, dy, ws, dx);
}

template void Reserve<float>(int, int, int, int, int, int, Workspace<float>*);
template void Reserve<double>(int, int, int, int, int, int, Workspace<double>*);
template void BlockForward<float>(const BlockMaps<float>&, int, const ConstCols<float>&, int,
                                  Workspace<float>*, Eigen::Ref<Matrix<float>>);
template void BlockForward<double>(const BlockMaps<double>&, int, const ConstCols<double>&, int,
                                   Workspace<double>*, Eigen::Ref<Matrix<double>>);
template void BlockBackward<float>(BlockMaps<float>&, int, bool, const ConstCols<float>&,
                                   Workspace<float>*, Eigen::Ref<Matrix<float>>);
template void BlockBackward<double>(BlockMaps<double>&, int, bool, const ConstCols<double>&,
                                    Workspace<double>*, Eigen::Ref<Matrix<double>>);

}  // namespace cemrrl::nn::attention_internal
