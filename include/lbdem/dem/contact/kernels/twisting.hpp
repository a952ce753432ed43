// Twisting resistance (physics.md §4.5, Marshall 2009 Eqs. 32-33, LAMMPS `twisting marshall`):
// M_T = -k_Q ξ_T - η_Q Ω_T, k_Q = k_T a²/2, η_Q = η_T a²/2, Ω_T = (ω_i - ω_j)·n, capped at
// M_crit = c·a·F_crit with F_crit = μ|F_ne + 2F_c| the sliding limit and c = 2/3 (uniform
// pressure, LAMMPS) or 3π/16 (Hertzian pressure): a deck parameter.
#pragma once
#include <cmath>

#include "lbdem/core/real.hpp"

namespace lbdem::dem::contact {

/// Twisting torque magnitude about n on particle i (the partner gets the opposite); xt updated.
inline Real twisting_torque(Real& xt, Real omega_t, Real k_q, Real eta_q, Real M_crit, Real dt) {
  xt += dt * omega_t;
  Real M = -k_q * xt - eta_q * omega_t;
  if (std::fabs(M) > M_crit) {
    M = std::copysign(M_crit, M);
    if (k_q > 0) xt = -(M + eta_q * omega_t) / k_q;
  }
  return M;
}

}  // namespace lbdem::dem::contact
