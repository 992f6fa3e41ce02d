#include "svd_oracle.hpp"

#include <Eigen/SVD>

namespace capstep_test {
namespace {

template <typename Scalar>
Svd<Scalar> jacobi_svd(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& A) {
  const Eigen::JacobiSVD<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> svd(
      A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return {svd.singularValues(), svd.matrixU(), svd.matrixV()};
}

}  // namespace

Svd<float> svd(const Eigen::MatrixXf& A) { return jacobi_svd<float>(A); }
Svd<double> svd(const Eigen::MatrixXd& A) { return jacobi_svd<double>(A); }

}  // namespace capstep_test
