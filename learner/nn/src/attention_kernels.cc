// Forward/backward maths of the post-norm transformer block (attention.h has the equations).
// Big GEMMs run on the whole [B·R, ·] batch; only the R×R softmax is per (sample, head).
#include "attention_kernels.h"

#include <algorithm>

namespace cemrrl::nn::attention_internal {
namespace {

constexpr double kNormEps = 1e-5;  // PyTorch nn.LayerNorm default

template <typename S>
Rows<S> Top(Mat<S>& m, int n) {
  return m.topRows(n);
}

template <typename S>
void GrowRows(Mat<S>& m, int n, int cols) {
  if (m.rows() < n || m.cols() != cols) m.resize(n, cols);
}

// y = x Wᵀ + b on all rows at once (one GEMM).
template <typename S>
void LinearForward(const LinearMaps<S>& l, const CRows<S>& x, Rows<S> y) {
  y.noalias() = x * l.w.transpose();
  y.rowwise() += l.b.transpose();
}

// dW += dyᵀ x, db += Σ_rows dy; dx = dy W (skipped when dx has no rows).
template <typename S>
void LinearBackward(LinearMaps<S>& l, const CRows<S>& x, const CRows<S>& dy, Rows<S> dx) {
  l.dw.noalias() += dy.transpose() * x;
  l.db.noalias() += dy.colwise().sum().transpose();
  if (dx.rows() > 0) dx.noalias() = dy * l.w;
}

// Row-wise LayerNorm: x̂ = (u − mean) · rstd, rstd = 1/sqrt(var + eps), h = x̂ ⊙ γ + β.
template <typename S>
void NormForward(const NormMaps<S>& p, const CRows<S>& u, Rows<S> xhat,
                 Eigen::Ref<Vec<S>> rstd, Rows<S> h) {
  const S inv_width = S(1) / static_cast<S>(u.cols());
  rstd.noalias() = u.rowwise().sum() * inv_width;  // the row means, for now
  xhat = u.colwise() - rstd;
  rstd.noalias() = xhat.array().square().rowwise().sum().matrix() * inv_width;
  rstd = (rstd.array() + S(kNormEps)).rsqrt().matrix();
  xhat = rstd.asDiagonal() * xhat;
  h.noalias() = xhat * p.gamma.asDiagonal();
  h.rowwise() += p.beta.transpose();
}

// du = rstd ⊙ (g − mean(g) − x̂ ⊙ mean(g ⊙ x̂)) with g = dh ⊙ γ; accumulates dγ, dβ.
// dh is overwritten with g; mean_g, mean_gx are n-row scratch.
template <typename S>
void NormBackward(NormMaps<S>& p, const CRows<S>& xhat, const Eigen::Ref<const Vec<S>>& rstd,
                  Rows<S> dh, Rows<S> du, Eigen::Ref<Vec<S>> mean_g,
                  Eigen::Ref<Vec<S>> mean_gx) {
  const S inv_width = S(1) / static_cast<S>(xhat.cols());
  p.dgamma.noalias() += dh.cwiseProduct(xhat).colwise().sum().transpose();
  p.dbeta.noalias() += dh.colwise().sum().transpose();
  dh = dh * p.gamma.asDiagonal();
  mean_g.noalias() = dh.rowwise().sum() * inv_width;
  mean_gx.noalias() = dh.cwiseProduct(xhat).rowwise().sum() * inv_width;
  du = dh.colwise() - mean_g;
  du -= mean_gx.asDiagonal() * xhat;
  du = rstd.asDiagonal() * du;
}

// Row-wise softmax in place, max-shifted for stability.
template <typename S>
void SoftmaxRows(MatMap<S>& s, Eigen::Ref<Vec<S>> scratch) {
  scratch.noalias() = s.rowwise().maxCoeff();
  s = (s.colwise() - scratch).array().exp().matrix();
  scratch = s.rowwise().sum().cwiseInverse();
  s = scratch.asDiagonal() * s;
}

// Per (sample, head): P = softmax(Q_h K_hᵀ / sqrt(d_h)), O_h = P V_h.
template <typename S>
void AttendForward(int heads, int rows, Workspace<S>* ws, int n) {
  const int d = static_cast<int>(ws->o.cols());
  const int dh = d / heads;
  const S scale = S(1) / std::sqrt(static_cast<S>(dh));
  const int batch = n / rows;
  for (int b = 0; b < batch; ++b) {
    for (int h = 0; h < heads; ++h) {
      const int r0 = b * rows;
      MatMap<S> prob(ws->probs.data() + static_cast<size_t>(b * heads + h) * rows * rows,
                     rows, rows);
      prob.noalias() = (ws->qkv.block(r0, h * dh, rows, dh) *
                        ws->qkv.block(r0, d + h * dh, rows, dh).transpose()) * scale;
      SoftmaxRows<S>(prob, ws->row_a.head(rows));
      ws->o.block(r0, h * dh, rows, dh).noalias() =
          prob * ws->qkv.block(r0, 2 * d + h * dh, rows, dh);
    }
  }
}

// Per (sample, head): dP = dO_h V_hᵀ, dV_h = Pᵀ dO_h, dS = P ⊙ (dP − rowsum(P ⊙ dP)),
// dQ_h = dS K_h / sqrt(d_h), dK_h = dSᵀ Q_h / sqrt(d_h).
template <typename S>
void AttendBackward(int heads, int rows, Workspace<S>* ws, int n) {
  const int d = static_cast<int>(ws->o.cols());
  const int dh = d / heads;
  const S scale = S(1) / std::sqrt(static_cast<S>(dh));
  const int batch = n / rows;
  MatMap<S> ds(ws->dscore.data(), rows, rows);
  for (int b = 0; b < batch; ++b) {
    for (int h = 0; h < heads; ++h) {
      const int r0 = b * rows;
      const MatMap<S> prob(ws->probs.data() + static_cast<size_t>(b * heads + h) * rows * rows,
                           rows, rows);
      const Eigen::Block<Mat<S>> d_o = ws->dord.block(r0, h * dh, rows, dh);
      ds.noalias() = d_o * ws->qkv.block(r0, 2 * d + h * dh, rows, dh).transpose();
      ws->dqkv.block(r0, 2 * d + h * dh, rows, dh).noalias() = prob.transpose() * d_o;
      Eigen::Ref<Vec<S>> row_dot = ws->row_a.head(rows);
      row_dot.noalias() = prob.cwiseProduct(ds).rowwise().sum();
      ds = prob.cwiseProduct(ds.colwise() - row_dot) * scale;
      ws->dqkv.block(r0, h * dh, rows, dh).noalias() =
          ds * ws->qkv.block(r0, d + h * dh, rows, dh);
      ws->dqkv.block(r0, d + h * dh, rows, dh).noalias() =
          ds.transpose() * ws->qkv.block(r0, h * dh, rows, dh);
    }
  }
}

}  // namespace

template <typename S>
void Reserve(int n, int rows, int in_dim, int d, int f, int heads, Workspace<S>* ws) {
  if (n > ws->capacity || ws->x.cols() != in_dim) {
    const int cap = std::max(n, ws->capacity);
    for (Mat<S>* m : {&ws->e, &ws->o, &ws->u, &ws->xhat1, &ws->h1, &ws->xhat2, &ws->h2,
                      &ws->dh, &ws->du, &ws->de, &ws->dord}) {
      GrowRows(*m, cap, d);
    }
    GrowRows(ws->x, cap, in_dim);
    GrowRows(ws->qkv, cap, 3 * d);
    GrowRows(ws->dqkv, cap, 3 * d);
    GrowRows(ws->f1, cap, f);
    GrowRows(ws->df1, cap, f);
    for (Vec<S>* v : {&ws->rstd1, &ws->rstd2, &ws->row_a, &ws->row_b}) v->resize(cap);
    ws->capacity = cap;
  }
  const size_t probs = static_cast<size_t>(n) * heads * rows;  // B·H·R·R
  if (probs > ws->probs.size()) ws->probs.resize(probs);
  const size_t square = static_cast<size_t>(rows) * rows;
  if (square > ws->dscore.size()) ws->dscore.resize(square);
}

template <typename S>
void BlockForward(const BlockMaps<S>& p, int heads, const CRows<S>& x, int rows,
                  Workspace<S>* ws, Eigen::Ref<Mat<S>> y) {
  const int n = static_cast<int>(x.rows());
  Top(ws->x, n) = x;
  // E = ReLU(X Weᵀ + be), per row.
  LinearForward<S>(p.embed, Top(ws->x, n), Top(ws->e, n));
  Top(ws->e, n) = Top(ws->e, n).cwiseMax(S(0));
  // [Q K V] = E Wqkvᵀ + bqkv, then the heads.
  LinearForward<S>(p.qkv, Top(ws->e, n), Top(ws->qkv, n));
  AttendForward<S>(heads, rows, ws, n);
  // U1 = E + O Woᵀ + bo; H1 = LN1(U1).
  LinearForward<S>(p.out, Top(ws->o, n), Top(ws->u, n));
  Top(ws->u, n) += Top(ws->e, n);
  NormForward<S>(p.norm1, Top(ws->u, n), Top(ws->xhat1, n), ws->rstd1.head(n), Top(ws->h1, n));
  // U2 = H1 + ReLU(H1 W1ᵀ + b1) W2ᵀ + b2; H2 = LN2(U2).
  LinearForward<S>(p.ffn1, Top(ws->h1, n), Top(ws->f1, n));
  Top(ws->f1, n) = Top(ws->f1, n).cwiseMax(S(0));
  LinearForward<S>(p.ffn2, Top(ws->f1, n), Top(ws->u, n));
  Top(ws->u, n) += Top(ws->h1, n);
  NormForward<S>(p.norm2, Top(ws->u, n), Top(ws->xhat2, n), ws->rstd2.head(n), Top(ws->h2, n));
  // y_b = mean over the sample's rows.
  const S inv_rows = S(1) / static_cast<S>(rows);
  for (int b = 0; b < n / rows; ++b) {
    y.row(b).noalias() = ws->h2.middleRows(b * rows, rows).colwise().sum() * inv_rows;
  }
}

template <typename S>
void BlockBackward(BlockMaps<S>& p, int heads, int rows, const Eigen::Ref<const Mat<S>>& dy,
                   Workspace<S>* ws, Eigen::Ref<Mat<S>> dx) {
  const int batch = static_cast<int>(dy.rows());
  const int n = batch * rows;
  CEMRRL_CHECK(n <= ws->capacity);
  // dH2 row = dy_b / R (mean over rows).
  const S inv_rows = S(1) / static_cast<S>(rows);
  for (int b = 0; b < batch; ++b) {
    ws->dh.middleRows(b * rows, rows).rowwise() = dy.row(b) * inv_rows;
  }
  NormBackward<S>(p.norm2, Top(ws->xhat2, n), ws->rstd2.head(n), Top(ws->dh, n), Top(ws->du, n),
                  ws->row_a.head(n), ws->row_b.head(n));
  // FFN: dF1 = (dU2 W2) ⊙ [F1 > 0]; dH1 = dU2 + dF1 W1.
  LinearBackward<S>(p.ffn2, Top(ws->f1, n), Top(ws->du, n), Top(ws->df1, n));
  Top(ws->df1, n) = (Top(ws->f1, n).array() > S(0)).select(Top(ws->df1, n), S(0));
  LinearBackward<S>(p.ffn1, Top(ws->h1, n), Top(ws->df1, n), Top(ws->dh, n));
  Top(ws->dh, n) += Top(ws->du, n);
  NormBackward<S>(p.norm1, Top(ws->xhat1, n), ws->rstd1.head(n), Top(ws->dh, n), Top(ws->du, n),
                  ws->row_a.head(n), ws->row_b.head(n));
  // dU1 flows to the attention output and (residual) to E.
  LinearBackward<S>(p.out, Top(ws->o, n), Top(ws->du, n), Top(ws->dord, n));
  AttendBackward<S>(heads, rows, ws, n);
  LinearBackward<S>(p.qkv, Top(ws->e, n), Top(ws->dqkv, n), Top(ws->de, n));
  Top(ws->de, n) += Top(ws->du, n);
  Top(ws->de, n) = (Top(ws->e, n).array() > S(0)).select(Top(ws->de, n), S(0));
  // dX = dZe We, skipped when the caller passes an empty dx.
  LinearBackward<S>(p.embed, Top(ws->x, n), Top(ws->de, n), dx);
}

template void Reserve<float>(int, int, int, int, int, int, Workspace<float>*);
template void Reserve<double>(int, int, int, int, int, int, Workspace<double>*);
template void BlockForward<float>(const BlockMaps<float>&, int, const CRows<float>&, int,
                                  Workspace<float>*, Eigen::Ref<Mat<float>>);
template void BlockForward<double>(const BlockMaps<double>&, int, const CRows<double>&, int,
                                   Workspace<double>*, Eigen::Ref<Mat<double>>);
template void BlockBackward<float>(BlockMaps<float>&, int, int, const Eigen::Ref<const Mat<float>>&,
                                   Workspace<float>*, Eigen::Ref<Mat<float>>);
template void BlockBackward<double>(BlockMaps<double>&, int, int,
                                    const Eigen::Ref<const Mat<double>>&, Workspace<double>*,
                                    Eigen::Ref<Mat<double>>);

}  // namespace cemrrl::nn::attention_internal
