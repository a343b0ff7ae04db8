// Forward/backward maths of the post-norm transformer block (attention.h has the equations).
// The projections and the FFN are single GEMMs over all B·R columns; only the R×R softmax
// runs per (sample, head).
#include "attention_kernels.h"

#include <algorithm>
#include <cmath>

#include "cemrrl/base/check.h"
#include "cemrrl/nn/layer_norm.h"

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

// y = W x + b over all columns at once (one GEMM). Starting from b and accumulating
// saves the zero-fill Eigen does before an assigning GEMM. With add_residual, y += W x + b.
template <typename T>
void LinearForward(const LinearMaps<T>& l, const ConstCols<T>& x, Cols<T> y,
                   bool add_residual = false) {
  if (add_residual) {
    y.colwise() += l.b.col(0);
  } else {
    y.colwise() = l.b.col(0);
  }
  y.noalias() += l.w * x;
}

// dW += dy xᵀ, db += Σ_columns dy (when want_params); dx = Wᵀ dy (when dx has columns).
template <typename T>
void LinearBackward(LinearMaps<T>& l, bool want_params, const ConstCols<T>& x,
                    const ConstCols<T>& dy, Cols<T> dx) {
  if (want_params) {
    l.dw.noalias() += dy * x.transpose();
    l.db.col(0).noalias() += dy.rowwise().sum();
  }
  if (dx.cols() > 0) dx.noalias() = l.w.transpose() * dy;
}

// Per column: x̂ = (u − mean) · rstd, rstd = 1/sqrt(var + eps) (biased var), h = x̂ ⊙ gain + bias.
template <typename T>
void NormForward(const NormMaps<T>& p, const ConstCols<T>& u, Cols<T> xhat,
                 Eigen::Ref<RowVector<T>> rstd, Cols<T> h) {
  const T inv_width = T(1) / static_cast<T>(u.rows());
  rstd.noalias() = u.colwise().sum() * inv_width;  // the column means, for now
  xhat = u.rowwise() - rstd;
  rstd.noalias() = xhat.array().square().colwise().sum().matrix() * inv_width;
  rstd = (rstd.array() + T(kLayerNormEps)).rsqrt().matrix();
  xhat = xhat * rstd.asDiagonal();
  h.noalias() = p.gain.col(0).asDiagonal() * xhat;
  h.colwise() += p.bias.col(0);
}

// du = rstd ⊙ (g − mean(g) − x̂ ⊙ mean(g ⊙ x̂)) with g = gain ⊙ dh, per column; accumulates
// d gain, d bias when want_params. dh is overwritten with g.
template <typename T>
void NormBackward(NormMaps<T>& p, bool want_params, const ConstCols<T>& xhat,
                  const Eigen::Ref<const RowVector<T>>& rstd, Cols<T> dh, Cols<T> du,
                  Workspace<T>* ws) {
  const int n = static_cast<int>(xhat.cols());
  const T inv_width = T(1) / static_cast<T>(xhat.rows());
  if (want_params) {
    p.dgain.col(0).noalias() += dh.cwiseProduct(xhat).rowwise().sum();
    p.dbias.col(0).noalias() += dh.rowwise().sum();
  }
  dh = p.gain.col(0).asDiagonal() * dh;
  Eigen::Ref<RowVector<T>> mean_g = ws->col_a.head(n);
  Eigen::Ref<RowVector<T>> mean_gx = ws->col_b.head(n);
  mean_g.noalias() = dh.colwise().sum() * inv_width;
  mean_gx.noalias() = dh.cwiseProduct(xhat).colwise().sum() * inv_width;
  du = dh.rowwise() - mean_g;
  du -= xhat * mean_gx.asDiagonal();
  du = du * rstd.asDiagonal();
}

// Column-wise softmax in place, max-shifted for stability.
template <typename T>
void SoftmaxCols(MatrixMap<T>& s, Eigen::Ref<RowVector<T>> scratch) {
  scratch.noalias() = s.colwise().maxCoeff();
  s = (s.rowwise() - scratch).array().exp().matrix();
  scratch = s.colwise().sum().cwiseInverse();
  s = s * scratch.asDiagonal();
}

template <typename T>
MatrixMap<T> ProbsOf(Workspace<T>* ws, int sample, int head, int heads) {
  const int r = ws->rows;
  return MatrixMap<T>(ws->probs.data() + static_cast<size_t>(sample * heads + head) * r * r, r, r);
}

// Per (sample, head), keys j × queries i: Pᵀ = softmax_j(K_hᵀ Q_h / sqrt(d_h)), O_h = V_h Pᵀ.
template <typename T>
void AttendForward(int heads, Workspace<T>* ws) {
  const int d = static_cast<int>(ws->o.rows());
  const int dh = d / heads;
  const int r = ws->rows;
  const T scale = T(1) / std::sqrt(static_cast<T>(dh));
  for (int b = 0; b < ws->n / r; ++b) {
    for (int h = 0; h < heads; ++h) {
      MatrixMap<T> pt = ProbsOf(ws, b, h, heads);
      pt.noalias() = (ws->qkv.block(d + h * dh, b * r, dh, r).transpose() *
                      ws->qkv.block(h * dh, b * r, dh, r)) * scale;
      SoftmaxCols<T>(pt, ws->col_a.head(r));
      ws->o.block(h * dh, b * r, dh, r).noalias() = ws->qkv.block(2 * d + h * dh, b * r, dh, r) * pt;
    }
  }
}

// Per (sample, head): dPᵀ = V_hᵀ dO_h, dV_h = dO_h P, dSᵀ = Pᵀ ⊙ (dPᵀ − colsum(Pᵀ ⊙ dPᵀ)),
// dQ_h = K_h dSᵀ / sqrt(d_h), dK_h = Q_h dS / sqrt(d_h).
template <typename T>
void AttendBackward(int heads, Workspace<T>* ws) {
  const int d = static_cast<int>(ws->o.rows());
  const int dh = d / heads;
  const int r = ws->rows;
  const T scale = T(1) / std::sqrt(static_cast<T>(dh));
  MatrixMap<T> ds(ws->dscore.data(), r, r);
  Eigen::Ref<RowVector<T>> col_dot = ws->col_a.head(r);
  for (int b = 0; b < ws->n / r; ++b) {
    for (int h = 0; h < heads; ++h) {
      const MatrixMap<T> pt = ProbsOf(ws, b, h, heads);
      const Eigen::Block<Matrix<T>> d_o = ws->dord.block(h * dh, b * r, dh, r);
      ds.noalias() = ws->qkv.block(2 * d + h * dh, b * r, dh, r).transpose() * d_o;
      ws->dqkv.block(2 * d + h * dh, b * r, dh, r).noalias() = d_o * pt.transpose();
      col_dot.noalias() = pt.cwiseProduct(ds).colwise().sum();
      ds = pt.cwiseProduct(ds.rowwise() - col_dot) * scale;
      ws->dqkv.block(h * dh, b * r, dh, r).noalias() = ws->qkv.block(d + h * dh, b * r, dh, r) * ds;
      ws->dqkv.block(d + h * dh, b * r, dh, r).noalias() =
          ws->qkv.block(h * dh, b * r, dh, r) * ds.transpose();
    }
  }
}

}  // namespace

template <typename T>
void Reserve(int n, int rows, int in_dim, int d, int f, int heads, Workspace<T>* ws) {
  if (n > ws->capacity || ws->x.rows() != in_dim) {
    const int cap = std::max(n, ws->capacity);
    for (Matrix<T>* m : {&ws->e, &ws->o, &ws->u, &ws->xhat1, &ws->h1, &ws->xhat2, &ws->h2,
                         &ws->dh, &ws->du, &ws->de, &ws->dord}) {
      GrowCols(m, d, cap);
    }
    GrowCols(&ws->x, in_dim, cap);
    GrowCols(&ws->qkv, 3 * d, cap);
    GrowCols(&ws->dqkv, 3 * d, cap);
    GrowCols(&ws->f1, f, cap);
    GrowCols(&ws->df1, f, cap);
    for (RowVector<T>* v : {&ws->rstd1, &ws->rstd2, &ws->col_a, &ws->col_b}) v->resize(cap);
    ws->capacity = cap;
  }
  // B·H·R² softmax entries <= capacity·H·max_rows, so any later call with B·R and R within
  // the maxima seen fits without allocating.
  ws->max_rows = std::max(ws->max_rows, rows);
  const size_t probs = static_cast<size_t>(ws->capacity) * heads * ws->max_rows;
  if (probs > ws->probs.size()) ws->probs.resize(probs);
  const size_t square = static_cast<size_t>(ws->max_rows) * ws->max_rows;
  if (square > ws->dscore.size()) ws->dscore.resize(square);
  ws->n = n;
  ws->rows = rows;
}

template <typename T>
void BlockForward(const BlockMaps<T>& p, int heads, const ConstCols<T>& x, int rows,
                  Workspace<T>* ws, Eigen::Ref<Matrix<T>> y) {
  const int n = ws->n;
  CEMRRL_CHECK(x.cols() == n && ws->rows == rows);
  Left(ws->x, n) = x;
  // E = ReLU(We x + be), per row of the set.
  LinearForward<T>(p.embed, Left(ws->x, n), Left(ws->e, n));
  Left(ws->e, n) = Left(ws->e, n).cwiseMax(T(0));
  // [Q; K; V] = Wqkv E + bqkv, then the heads.
  LinearForward<T>(p.qkv, Left(ws->e, n), Left(ws->qkv, n));
  AttendForward<T>(heads, ws);
  // U1 = E + Wo O + bo; H1 = LN1(U1).
  Left(ws->u, n) = Left(ws->e, n);
  LinearForward<T>(p.out, Left(ws->o, n), Left(ws->u, n), /*add_residual=*/true);
  NormForward<T>(p.norm1, Left(ws->u, n), Left(ws->xhat1, n), ws->rstd1.head(n), Left(ws->h1, n));
  // U2 = H1 + W2 ReLU(W1 H1 + b1) + b2; H2 = LN2(U2).
  LinearForward<T>(p.ffn1, Left(ws->h1, n), Left(ws->f1, n));
  Left(ws->f1, n) = Left(ws->f1, n).cwiseMax(T(0));
  Left(ws->u, n) = Left(ws->h1, n);
  LinearForward<T>(p.ffn2, Left(ws->f1, n), Left(ws->u, n), /*add_residual=*/true);
  NormForward<T>(p.norm2, Left(ws->u, n), Left(ws->xhat2, n), ws->rstd2.head(n), Left(ws->h2, n));
  // y_b = mean over the sample's rows.
  const T inv_rows = T(1) / static_cast<T>(rows);
  for (int b = 0; b < n / rows; ++b) {
    y.col(b).noalias() = ws->h2.middleCols(b * rows, rows).rowwise().sum() * inv_rows;
  }
}

template <typename T>
void BlockBackward(BlockMaps<T>& p, int heads, bool want_params, const ConstCols<T>& dy,
                   Workspace<T>* ws, Eigen::Ref<Matrix<T>> dx) {
  const int n = ws->n;
  const int rows = ws->rows;
  CEMRRL_CHECK(dy.cols() * rows == n);
  const bool wp = want_params;
  // dH2 column = dy_b / R (mean over rows).
  const T inv_rows = T(1) / static_cast<T>(rows);
  for (int b = 0; b < n / rows; ++b) {
    ws->dh.middleCols(b * rows, rows).colwise() = dy.col(b) * inv_rows;
  }
  NormBackward<T>(p.norm2, wp, Left(ws->xhat2, n), ws->rstd2.head(n), Left(ws->dh, n),
                  Left(ws->du, n), ws);
  // FFN: dF1 = (W2ᵀ dU2) ⊙ [F1 > 0]; dH1 = dU2 + W1ᵀ dF1.
  LinearBackward<T>(p.ffn2, wp, Left(ws->f1, n), Left(ws->du, n), Left(ws->df1, n));
  Left(ws->df1, n) = (Left(ws->f1, n).array() > T(0)).select(Left(ws->df1, n), T(0));
  LinearBackward<T>(p.ffn1, wp, Left(ws->h1, n), Left(ws->df1, n), Left(ws->dh, n));
  Left(ws->dh, n) += Left(ws->du, n);
  NormBackward<T>(p.norm1, wp, Left(ws->xhat1, n), ws->rstd1.head(n), Left(ws->dh, n),
                  Left(ws->du, n), ws);
  // dU1 flows to the attention output and, through the residual, to E.
  LinearBackward<T>(p.out, wp, Left(ws->o, n), Left(ws->du, n), Left(ws->dord, n));
  AttendBackward<T>(heads, ws);
  LinearBackward<T>(p.qkv, wp, Left(ws->e, n), Left(ws->dqkv, n), Left(ws->de, n));
  Left(ws->de, n) += Left(ws->du, n);
  Left(ws->de, n) = (Left(ws->e, n).array() > T(0)).select(Left(ws->de, n), T(0));
  // dX = Weᵀ dZe (skipped when dx has no columns).
  LinearBackward<T>(p.embed, wp, Left(ws->x, n), Left(ws->de, n), dx);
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
