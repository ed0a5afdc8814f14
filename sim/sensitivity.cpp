#include "sim/sensitivity.hpp"

#include "sim/blocks.hpp"

namespace usv {

TauSensitivity tau_sensitivity(const Params& p) {
  const double b = NorrbinModel::from(p).b;
  TauSensitivity s{};
  s.tau_per_level_psi = p.c1 * p.chi_psi / (p.varsigma * b);
  s.tau_per_level_r = p.c2 * p.chi_r / b;
  // The ESO is linear: its response to a step of the measurement from rest,
  // with the command term held at zero, is the response to one level. One
  // classic RK4 step, as the loop takes it.
  const EsoGains l = EsoGains::from(p.epsilon);
  const double y = p.chi_psi, h = p.dt;
  auto f = [&](double z1, double z2, double z3) { return eso_rates(l, z1, z2, z3, y, 0.0); };
  const EsoRates<double> k1 = f(0, 0, 0);
  const EsoRates<double> k2 = f(h / 2 * k1.z1, h / 2 * k1.z2, h / 2 * k1.z3);
  const EsoRates<double> k3 = f(h / 2 * k2.z1, h / 2 * k2.z2, h / 2 * k2.z3);
  const EsoRates<double> k4 = f(h * k3.z1, h * k3.z2, h * k3.z3);
  s.sigma_per_level_psi = h / 6 * (k1.z3 + 2 * k2.z3 + 2 * k3.z3 + k4.z3);
  s.tau_per_level_psi_via_observer = s.sigma_per_level_psi / b;
  return s;
}

}  // namespace usv
