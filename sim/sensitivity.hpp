// Why the rudder chatters: how far one quantization level of a measured
// channel moves the command tau, from the control law with the gains and
// steps in force (docs/MODEL.md, section 9).
#pragma once

#include "sim/params.hpp"

namespace usv {

struct TauSensitivity {
  // Q(psi) one level up moves xbar2 by -c1 chi_psi (eq. 15) and alpha' by
  // -c1 chi_psi / varsigma (eq. 16), so tau by c1 chi_psi / (varsigma b) (eq. 18), at once.
  double tau_per_level_psi;
  // Q(r) one level up moves eta2 by chi_r (eq. 14), so tau by c2 chi_r / b (eq. 18), at once.
  double tau_per_level_r;
  // One level of Q(psi) held over one sample period moves the observer's
  // estimate sigma_hat = z3 by this much (one RK4 step of eq. 17) ...
  double sigma_per_level_psi;
  // ... and so tau, at the next sample, by sigma_per_level_psi / b.
  double tau_per_level_psi_via_observer;
};

TauSensitivity tau_sensitivity(const Params& p);

}  // namespace usv
