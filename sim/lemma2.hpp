// Lemma 2's constants (docs/MODEL.md, section 10), as plain numbers: the
// solution P of A^T P + P A + Q = 0 (eq. 30) for Q = I, ||P B|| and
// lambda_min(Q), and the ultimate bound of eq. (33). sim/lyapunov.hpp has the
// Eigen side that computes them.
#pragma once

#include <array>

namespace usv {

struct Lemma2 {
  std::array<std::array<double, 3>, 3> P;
  double norm_PB;
  double lambda_min_Q;

  // ||theta|| <= 2 eps ||P B|| f* / lambda_min(Q)   (33)
  double bound(double eps, double f_star) const { return 2.0 * eps * norm_PB * f_star / lambda_min_Q; }
};

Lemma2 lemma2_constants();

}  // namespace usv
