// Lemma 2: the ESO error dynamics eps theta' = A theta + eps B f' (eq. 29).
#pragma once

#include <Eigen/Dense>

namespace usv {

// A = [[-3,1,0],[-3,0,1],[-1,0,0]], B = [0,0,1]^T (eq. 29).
Eigen::Matrix3d eso_error_matrix();
Eigen::Vector3d eso_error_input();

// Solves the Lyapunov equation A^T P + P A + Q = 0 (eq. 30) for P, by the
// Kronecker form (I (x) A^T + A^T (x) I) vec(P) = -vec(Q). A must be Hurwitz.
Eigen::Matrix3d solve_lyapunov(const Eigen::Matrix3d& A, const Eigen::Matrix3d& Q);

// The constants of the ultimate bound (eq. 33) with Q = I:
//   ||theta|| <= 2 eps ||P B|| f* / lambda_min(Q).
struct Lemma2 {
  Eigen::Matrix3d P;
  double norm_PB;
  double lambda_min_Q;

  double bound(double eps, double f_star) const { return 2.0 * eps * norm_PB * f_star / lambda_min_Q; }
};

Lemma2 lemma2_constants();

}  // namespace usv
