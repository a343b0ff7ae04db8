#include "cemrrl/nn/discrete_actions.h"

#include <limits>

#include "cemrrl/base/check.h"

namespace cemrrl::nn {

int DiscreteActions::IndexOf(std::span<const float> action) const {
  CEMRRL_CHECK(!table.empty() && static_cast<int>(action.size()) == kActionDim);
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int k = 0; k < size(); ++k) {
    double d = 0;
    for (int j = 0; j < kActionDim; ++j) {
      const double e = static_cast<double>(table[k][j]) - action[j];
      d += e * e;
    }
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

template <typename T>
int Argmax(const Eigen::Ref<const Vector<T>>& q) {
  CEMRRL_CHECK(q.size() > 0);
  Eigen::Index best = 0;
  q.maxCoeff(&best);  // Eigen returns the first maximum
  return static_cast<int>(best);
}

int EpsilonGreedy(int greedy, int n, double epsilon, Rng* rng, double* probability) {
  CEMRRL_CHECK(n > 0 && greedy >= 0 && greedy < n);
  int k = greedy;
  if (rng->Uniform() < epsilon) k = static_cast<int>(rng->UniformInt(static_cast<uint64_t>(n)));
  if (probability != nullptr) *probability = (k == greedy ? 1.0 - epsilon : 0.0) + epsilon / n;
  return k;
}

template int Argmax<float>(const Eigen::Ref<const Vector<float>>&);
template int Argmax<double>(const Eigen::Ref<const Vector<double>>&);

}  // namespace cemrrl::nn
