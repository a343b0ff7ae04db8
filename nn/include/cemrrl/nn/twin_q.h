// Twin-Q critic helpers. The paper's critic (docs/behaviour.md §5.1) is one Mlp trunk with two output units:
//   sizes {3 robots' inputs + 6 actions, 256, 256, 2}, ReLU; row 0 is Q1, row 1 is Q2.
// dQ/d(input) for the actor loss comes from Mlp::Backward(..., GradMode::kInputOnly); the
// action gradient is the bottom rows of dx (the actions are the last inputs).
#pragma once

#include <vector>

#include "cemrrl/nn/mlp.h"
#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

// MlpConfig {in, hidden..., 2} with ReLU and no LayerNorm.
MlpConfig TwinQConfig(int in, const std::vector<int>& hidden = {256, 256});

// *min_q [1, batch] = min(Q1, Q2) per sample for q [2, batch].
template <typename T>
void MinQ(const In<T>& q, RowVector<T>* min_q);

// *d_q [2, batch]: routes d_min [1, batch] to the smaller head of each sample (ties -> Q1),
// the subgradient of min.
template <typename T>
void MinQBackward(const In<T>& q, const RowIn<T>& d_min,
                  Matrix<T>* d_q);

}  // namespace cemrrl::nn
