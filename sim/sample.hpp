// The record of one sample of the loop, as every consumer sees it.
#pragma once

namespace usv {

// Everything known at sample k: the state at t_k before the step and the
// controller values computed at t_k.
struct Sample {
  long long k = 0;
  double t = 0;
  double psi = 0, r = 0;          // plant state, deg and deg/s
  double psi_d = 0, r_d = 0;      // x1d and x1d'
  double q_psi = 0, q_r = 0;      // quantized measurements (eq. 3)
  double eta1 = 0, xbar2 = 0;     // (13), (15)
  double alpha = 0, alpha_dot = 0;  // filter state and rate (16)
  double eta2 = 0;                // (14)
  double z1 = 0, z2 = 0, sigma_hat = 0;  // ESO state (17)
  double tau = 0;                 // control law (18)
  double q_tau = 0;               // quantized command Q(tau)
  double u = 0;                   // rudder applied (Q(tau) after optional limits)
  double tau_bar = 0;             // auxiliary non-quantized command (12)
  // Shadow: the auxiliary design (4)-(12) on the true states.
  double xbar2_bar = 0, alpha_bar = 0, alpha_bar_dot = 0, eta2_bar = 0;
  double z1_bar = 0, z2_bar = 0, sigma_hat_bar = 0;
  double omega = 0;               // disturbance omega(t_k)
  double f = 0;                   // true f = a1 r + a2 r^3 + omega
  double f_dot = 0;               // df/dt at t_k along the trajectory
};

}  // namespace usv
