// Rolling resistance (physics.md §4.5): Dominik-Tielens spring k_R = 4F_c(a/a0)^{3/2} (units of
// force) on the rolling displacement ξ_R (a length), capped at |ξ_R| = ξ_crit. Rolling
// velocity v_R = -R*(ω_i - ω_j) × n (LAMMPS/Luding/Wang form): zero for rigid co-rotation.
#pragma once
#include <cmath>

#include "lbdem/dem/contact/kernels/mindlin.hpp"

namespace lbdem::dem::contact {

inline V3 rolling_velocity(Real R_eff, V3 w_rel, V3 n) {
  return -R_eff * cross(w_rel, n);
}

/// Torque on particle i (the partner gets the opposite); xr updated.
inline V3 rolling_torque(V3& xr, V3 n, V3 v_r, Real k_r, Real xi_crit, Real dt) {
  xr = rotate_into_plane(xr, n);
  xr += dt * v_r;
  const Real m2 = dot(xr, xr);
  if (m2 > xi_crit * xi_crit) xr = (xi_crit / std::sqrt(m2)) * xr;
  return k_r * cross(n, xr);
}

}  // namespace lbdem::dem::contact
