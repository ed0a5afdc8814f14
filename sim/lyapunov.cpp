#include "sim/lyapunov.hpp"

namespace usv {

Eigen::Matrix3d eso_error_matrix() {
  Eigen::Matrix3d A;
  A << -3, 1, 0,
       -3, 0, 1,
       -1, 0, 0;
  return A;
}

Eigen::Vector3d eso_error_input() { return Eigen::Vector3d(0, 0, 1); }

Eigen::Matrix3d solve_lyapunov(const Eigen::Matrix3d& A, const Eigen::Matrix3d& Q) {
  // vec(A^T P + P A) = (I (x) A^T + A^T (x) I) vec(P), column-major vec.
  Eigen::Matrix<double, 9, 9> L = Eigen::Matrix<double, 9, 9>::Zero();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d At = A.transpose();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      L.block<3, 3>(3 * i, 3 * j) = I(i, j) * At + At(i, j) * I;
    }
  }
  const Eigen::Matrix<double, 9, 1> q = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(Q.data());
  const Eigen::Matrix<double, 9, 1> p = L.fullPivLu().solve(-q);
  Eigen::Matrix3d P = Eigen::Map<const Eigen::Matrix3d>(p.data());
  return 0.5 * (P + P.transpose());  // exact solution is symmetric; remove round-off skew
}

Lemma2 lemma2_constants() {
  const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d P = solve_lyapunov(eso_error_matrix(), Q);
  Lemma2 l{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) l.P[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = P(i, j);
  }
  l.norm_PB = (P * eso_error_input()).norm();
  l.lambda_min_Q = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(Q).eigenvalues().minCoeff();
  return l;
}

}  // namespace usv
