#include <Eigen/Core>

#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

void SetNumThreads(int n) { Eigen::setNbThreads(n <= 0 ? 1 : n); }
int NumThreads() { return Eigen::nbThreads(); }

}  // namespace cemrrl::nn
