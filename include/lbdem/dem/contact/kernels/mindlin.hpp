// Sliding (physics.md §4.5, Marshall 2009): Mindlin-type spring k_T = 8G*a on the accumulated
// tangential displacement ξ_s (rotated into the current tangent plane each step, magnitude
// preserved [LU08]), dashpot η_T, Coulomb limit F_crit = μ|F_ne + 2F_c| (F_c = 0 without
// adhesion). On slip the spring is reset so that spring + dashpot equals the capped force
// (the LAMMPS `mindlin` form of "rescale ξ_s to the limit").
#pragma once
#include <cmath>

#include "lbdem/dem/vec3.hpp"

namespace lbdem::dem::contact {

/// Rotate ξ into the plane normal to n, keeping its length.
inline V3 rotate_into_plane(V3 xi, V3 n) {
  const Real m2 = dot(xi, xi);
  if (m2 == 0) return xi;
  V3 p = xi - dot(xi, n) * n;
  const Real p2 = dot(p, p);
  if (p2 == 0) return V3{};
  return std::sqrt(m2 / p2) * p;
}

/// Tangential force on particle i. xi: sliding history (updated); vt: tangential slip velocity
/// of i relative to j at the contact point; F_crit ≥ 0.
inline V3 mindlin_force(V3& xi, V3 n, V3 vt, Real k_t, Real eta_t, Real F_crit, Real dt) {
  xi = rotate_into_plane(xi, n);
  xi += dt * vt;
  V3 F = -(k_t * xi) - eta_t * vt;
  const Real F2 = dot(F, F);
  if (F2 > F_crit * F_crit) {
    const Real Fm = std::sqrt(F2);
    F = (F_crit / Fm) * F;
    if (k_t > 0) xi = (-1.0 / k_t) * (F + eta_t * vt);
  }
  return F;
}

}  // namespace lbdem::dem::contact
