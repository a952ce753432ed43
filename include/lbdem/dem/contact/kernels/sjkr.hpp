// Simplified JKR cohesion (SJKR), the cohesion model of LIGGGHTS (`cohesion sjkr`), which the
// seed paper's DEM ran: while two bodies overlap, an attractive normal force k·A adds to the
// Hertz force, A the area of the circle where the two spheres intersect, k a cohesion energy
// density (J/m³). Apart there is no force: a contact forms and ends at δ = 0, with no pull-off
// hysteresis, unlike full JKR (jkr.hpp). docs/dem.md, "SJKR cohesion".
#pragma once
#include <cmath>

#include "lbdem/core/real.hpp"

namespace lbdem::dem::contact {

/// m², area of the intersection circle of two spheres of radii r_i, r_j at overlap δ > 0
/// (a² = ((r_i + r_j)² − d²)(d² − (r_i − r_j)²)/(4d²), d = r_i + r_j − δ, the form LIGGGHTS
/// writes); r_j = 0 stands for a wall of curvature radius R_eff seen by a sphere of radius
/// r_i: π δ (2R_eff − δ), exact for a plane (R_eff = r_i). Zero at δ ≤ 0.
inline Real sjkr_area(Real delta, Real r_i, Real r_j, Real R_eff) {
  if (!(delta > 0)) return 0;
  if (r_j <= 0) return kPi * delta * (2 * R_eff - delta);
  const Real s = r_i + r_j, d = s - delta, q = r_i - r_j;
  return kPi * (s * s - d * d) * (d * d - q * q) / (4 * d * d);
}

/// J/m³, the cohesion energy density whose largest attraction equals full JKR's pull-off
/// force F_c = 3πγR* for the same R*, E* and γ ("the same maximum pull"): with A ≈ 2πR*δ and
/// the Hertz force F_H = (4/3)E*√R* δ^{3/2}, the attraction kA − F_H peaks at
/// δ_m = (πk√R*/E*)² with the value (2/3)π³k³R*²/E*², so k = (9γE*²/(2π²R*))^{1/3}. The exact
/// area of two equal spheres, π(2R*δ − δ²/4), lowers the peak by a relative 3δ_m/(8R*):
/// 6.5·10⁻⁴ at the paper's φ = 1500, 3·10⁻³ at φ = 15 000 (test_contact_kernels).
inline Real sjkr_k_matching_pulloff(Real R, Real E, Real gamma) {
  return std::cbrt(9.0 * gamma * E * E / (2.0 * kPi * kPi * R));
}

/// m, overlap of the largest attraction, δ_m = (πk√R*/E*)² (small-overlap area).
inline Real sjkr_peak_overlap(Real k, Real R, Real E) {
  const Real x = kPi * k * std::sqrt(R) / E;
  return x * x;
}

/// N, the largest attraction (2/3)π³k³R*²/E*² at δ_m: the force that pulls the contact apart.
inline Real sjkr_max_pull(Real k, Real R, Real E) {
  return 2.0 / 3.0 * kPi * kPi * kPi * k * k * k * R * R / (E * E);
}

/// m, the zero-load overlap F_H = kA, δ_eq = (3πk√R*/(2E*))² = (9/4) δ_m.
inline Real sjkr_equilibrium_overlap(Real k, Real R, Real E) {
  return 2.25 * sjkr_peak_overlap(k, R, E);
}

/// s, period of the oscillation in the well about δ_eq, where dF/dδ = 2E*√(R*δ_eq) − 2πkR* =
/// πkR*: T = 2π sqrt(m*/(πkR*)) (the DEM step's SJKR criterion, T/30 as for JKR).
inline Real sjkr_well_period(Real k, Real R, Real m) {
  return 2.0 * kPi * std::sqrt(m / (kPi * k * R));
}

}  // namespace lbdem::dem::contact
