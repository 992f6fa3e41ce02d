// The singular value decomposition the IK tests check against, A = U diag(sigma) V^T with full U
// and V, sigma descending. Compiled once per binary (svd_oracle.cpp), on dynamic sizes: each
// fixed-size Eigen::JacobiSVD costs 10-25 CPU seconds to compile, more for non-square sizes.
#pragma once

#include <Eigen/Core>

namespace capstep_test {

template <typename Scalar>
struct Svd {
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> singular_values;
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> U, V;
};

Svd<float> svd(const Eigen::MatrixXf& A);
Svd<double> svd(const Eigen::MatrixXd& A);

/// The SVD of any (fixed-size) matrix expression.
template <typename Derived>
Svd<typename Derived::Scalar> svd_of(const Eigen::MatrixBase<Derived>& A) {
  return svd(Eigen::Matrix<typename Derived::Scalar, Eigen::Dynamic, Eigen::Dynamic>(A));
}

}  // namespace capstep_test
