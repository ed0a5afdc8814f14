// Lemma 2: the ESO error dynamics eps theta' = A theta + eps B f' (eq. 29),
// with Eigen. Included by .cpp files only: other headers use sim/lemma2.hpp.
#pragma once

#include <Eigen/Dense>

#include "sim/lemma2.hpp"

namespace usv {

// A = [[-3,1,0],[-3,0,1],[-1,0,0]], B = [0,0,1]^T (eq. 29).
Eigen::Matrix3d eso_error_matrix();
Eigen::Vector3d eso_error_input();

// Solves the Lyapunov equation A^T P + P A + Q = 0 (eq. 30) for P, by the
// Kronecker form (I (x) A^T + A^T (x) I) vec(P) = -vec(Q). A must be Hurwitz.
Eigen::Matrix3d solve_lyapunov(const Eigen::Matrix3d& A, const Eigen::Matrix3d& Q);

}  // namespace usv
