#include "cemrrl/nn/twin_q.h"

#include "cemrrl/base/check.h"

namespace cemrrl::nn {

MlpConfig TwinQConfig(int in, const std::vector<int>& hidden) {
  MlpConfig config;
  config.sizes.push_back(in);
  config.sizes.insert(config.sizes.end(), hidden.begin(), hidden.end());
  config.sizes.push_back(2);
  config.activation = Activation::kRelu;
  config.layer_norm = false;
  return config;
}

template <typename T>
void MinQ(const In<T>& q, RowVector<T>* min_q) {
  CEMRRL_CHECK(q.rows() == 2);
  *min_q = q.colwise().minCoeff();
}

template <typename T>
void MinQBackward(const In<T>& q, const RowIn<T>& d_min,
                  Matrix<T>* d_q) {
  CEMRRL_CHECK(q.rows() == 2 && d_min.cols() == q.cols());
  d_q->resize(2, q.cols());
  for (Eigen::Index j = 0; j < q.cols(); ++j) {
    const bool first = q(0, j) <= q(1, j);
    (*d_q)(0, j) = first ? d_min(j) : T(0);
    (*d_q)(1, j) = first ? T(0) : d_min(j);
  }
}

template void MinQ<float>(const ConstMatrixRef<float>&, RowVector<float>*);
template void MinQ<double>(const ConstMatrixRef<double>&, RowVector<double>*);
template void MinQBackward<float>(const ConstMatrixRef<float>&,
                                  const Eigen::Ref<const RowVector<float>>&, Matrix<float>*);
template void MinQBackward<double>(const ConstMatrixRef<double>&,
                                   const Eigen::Ref<const RowVector<double>>&, Matrix<double>*);

}  // namespace cemrrl::nn
