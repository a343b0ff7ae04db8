// Value-based acting (MR-Att-RL, docs/behaviour.md §5.8): a finite table of policy actions in
// [-1, 1]^2, each scored by one output of a Q-network, and the epsilon-greedy choice among
// them. The simulator still receives continuous actions: an index only selects a table row.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/nn/experience.h"
#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

struct DiscreteActions {
  std::vector<std::array<float, kActionDim>> table;  // index -> policy action in [-1, 1]^2

  int size() const { return static_cast<int>(table.size()); }
  // The index of the entry nearest to `action` (the first on ties): exact for an action that
  // was taken from the table, which is how the learner recovers the index from a stored step.
  int IndexOf(std::span<const float> action) const;
};

// Index of the largest value of q (the first on ties).
template <typename T>
int Argmax(const Eigen::Ref<const Vector<T>>& q);

// Epsilon-greedy choice among n actions whose greedy one is `greedy`: with probability
// epsilon a uniformly random index (which may be the greedy one), else `greedy`. Draws one
// uniform from rng, and one more index when exploring. *probability (optional) gets the
// behaviour probability of the returned index, (1 - epsilon)[k == greedy] + epsilon / n.
int EpsilonGreedy(int greedy, int n, double epsilon, Rng* rng, double* probability = nullptr);

}  // namespace cemrrl::nn
