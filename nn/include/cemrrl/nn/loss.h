// Losses on [features, batch] matrices. Each returns the scalar loss and, if grad is
// non-null, writes dL/d pred (same shape as pred). "E" is the mean over the batch columns.
#pragma once

#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

// PyTorch F.mse_loss: mean over ALL elements of (pred - target)^2.
template <typename T>
T MseLoss(const In<T>& pred, const In<T>& target, Matrix<T>* grad);

// E ||pred - target||_2^2 (sum over features, mean over batch), e.g. L_g of docs/behaviour.md §5.3.
template <typename T>
T SquaredErrorLoss(const In<T>& pred, const In<T>& target,
                   Matrix<T>* grad);

// E ||pred - target||_2, the RND loss L_f = E[N_s]. *norms (optional) gets the per-sample
// N_s [1, batch]. The gradient (pred - target) / (||.|| B) is taken as 0 where ||.|| == 0.
template <typename T>
T L2NormLoss(const In<T>& pred, const In<T>& target, Matrix<T>* grad,
             RowVector<T>* norms = nullptr);

// Twin-Q critic loss: mean_b (Q1 - y)^2 + mean_b (Q2 - y)^2 for q [2, B], y [1, B]
// (CleanRL's qf1_loss + qf2_loss). grad is [2, B].
template <typename T>
T TwinQLoss(const In<T>& q, const RowIn<T>& y,
            Matrix<T>* grad);

// Huber loss with threshold delta (PyTorch F.huber_loss, reduction "mean"): the mean over
// all elements of 0.5 e^2 where |e| <= delta, else delta (|e| - 0.5 delta), e = pred - target.
// Its gradient is e clipped to [-delta, delta] (over the element count), so one large TD
// error cannot dominate a DQN step.
template <typename T>
T HuberLoss(const In<T>& pred, const In<T>& target, std::type_identity_t<T> delta,
            Matrix<T>* grad);

// Mean of per-sample terms, E[x], with gradient 1/B per sample: helper for losses that
// are plain means of per-sample terms (actor loss, temperature losses). grad is [1, B].
template <typename T>
T MeanLoss(const RowIn<T>& per_sample, RowVector<T>* grad);

}  // namespace cemrrl::nn
