// JKR normal force in Marshall's form (physics.md §4.3; [JKR71], [MA09]). Full JKR, not sJKR.
// γ is the surface energy per surface (Marshall, LAMMPS): F_c = 3πγR*, work of adhesion w = 2γ.
#pragma once
#include <cmath>

#include "lbdem/core/real.hpp"

namespace lbdem::dem::contact {

inline const Real kCbrt6 = std::cbrt(6.0);
/// s_m = 6^{-1/3}: left end of the stable branch, where δ = -δ_c (physics.md §4.3).
inline const Real kJkrSMin = 1.0 / std::cbrt(6.0);
/// δ/δ_c at the load-controlled pull-off point x = 2^{-2/3}: -3^{-2/3} = -0.4807 (LAMMPS break).
inline const Real kJkrLoadPulloffRatio = -1.0 / std::cbrt(9.0);
/// a/a0 at δ = 0 on the stable branch: (4/9)^{1/3} (F = -8/9 F_c there).
inline const Real kJkrX0 = std::cbrt(4.0 / 9.0);

struct JkrConstants {
  Real F_c = 0;      ///< N, pull-off force 3πγR
  Real a0 = 0;       ///< m, zero-load contact radius (9πγR²/E)^{1/3}
  Real delta_c = 0;  ///< m, critical overlap a0²/(2·6^{1/3}R) (separation at δ = -δ_c)
};

/// physics.md §4.3: R = R*, E = E*, gamma = surface energy per surface.
inline JkrConstants jkr_constants(Real R, Real E, Real gamma) {
  JkrConstants c;
  c.F_c = 3.0 * kPi * gamma * R;
  c.a0 = std::cbrt(9.0 * kPi * gamma * R * R / E);
  c.delta_c = c.a0 * c.a0 / (2.0 * kCbrt6 * R);
  return c;
}

/// F_ne/F_c = 4x³ - 4x^{3/2}, x = a/a0 (repulsive positive).
inline Real jkr_force_ratio(Real x) {
  return 4.0 * x * x * x - 4.0 * x * std::sqrt(x);
}
/// The same in s = x^{1/2}: 4s³(s³ - 1) (no square root).
inline Real jkr_force_ratio_s(Real s) {
  const Real s3 = s * s * s;
  return 4.0 * s3 * (s3 - 1.0);
}
/// δ/δ_c = 6^{1/3}[2x² - (4/3)x^{1/2}].
inline Real jkr_overlap_ratio(Real x) {
  return kCbrt6 * (2.0 * x * x - 4.0 / 3.0 * std::sqrt(x));
}

/// Stable-branch root s = (a/a0)^{1/2} of g(s) = 2s⁴ - (4/3)s - D, D = δ/(6^{1/3}δ_c)
/// (physics.md §4.3). Newton converges monotonically from the right (g increasing and convex
/// for s ≥ s_m); a start left of the root overshoots to the right in one step. Bisection on
/// [s_m, s] takes over near the double root at δ = -δ_c. `s_guess` ≤ 0: no warm start.
inline Real jkr_s_from_D(Real D, Real s_guess) {
  Real s = s_guess > 1.001 * kJkrSMin ? s_guess
                                      : 1.5 * std::fmax(1.0, std::sqrt(std::sqrt(std::fabs(D))));
  for (int it = 0; it < 60; ++it) {
    const Real s3 = s * s * s;
    const Real g = 2.0 * s3 * s - 4.0 / 3.0 * s - D;
    const Real dg = 8.0 * s3 - 4.0 / 3.0;
    if (dg <= 0) break;
    const Real ds = g / dg;
    s -= ds;
    // Converged when this correction was tiny, or when the next one will be: Newton's next
    // correction is (g''/2g')·ds² = 12s²ds²/g' (g'' = 24s²), below 1e-14 s (one division less
    // per warm-started contact; near the double root g' → 0 and the test waits as before).
    if (std::fabs(ds) <= 1e-14 * s || 12.0 * s * s * ds * ds <= 1e-14 * s * dg) return s;
  }
  if (s < kJkrSMin) s = kJkrSMin;
  // Bisection fallback (double root near D = -6^{-1/3}).
  Real lo = kJkrSMin, hi = s;
  if (2.0 * hi * hi * hi * hi - 4.0 / 3.0 * hi - D < 0) return hi;
  for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
    const Real mid = 0.5 * (lo + hi);
    const Real g = 2.0 * mid * mid * mid * mid - 4.0 / 3.0 * mid - D;
    (g > 0 ? hi : lo) = mid;
  }
  return hi;
}

/// s = (a/a0)^{1/2} on the stable branch for overlap δ ≥ -δ_c; a_guess ≤ 0: no warm start.
inline Real jkr_root_s(Real delta, const JkrConstants& c, Real a_guess) {
  const Real D = delta / (kCbrt6 * c.delta_c);
  const Real s_guess = a_guess > 0 ? std::sqrt(a_guess / c.a0) : 0.0;
  return jkr_s_from_D(D, s_guess);
}

/// Elastic JKR stiffness dF/dδ at s = (a/a0)^{1/2}: F_c(24s⁵ - 12s²)/(δ_c 6^{1/3}(8s³ - 4/3))
/// (from F/F_c = 4s⁶ - 4s³ and δ/δ_c = 6^{1/3}(2s⁴ - 4s/3)); positive on the stable branch above
/// s³ = 1/2.
inline Real jkr_stiffness_s(Real s, const JkrConstants& c) {
  const Real s2 = s * s, s3 = s2 * s;
  return c.F_c * (24 * s3 * s2 - 12 * s2) / (c.delta_c * kCbrt6 * (8 * s3 - 4.0 / 3.0));
}

/// Contact radius a(δ) on the stable branch; requires δ ≥ -δ_c. a_guess ≤ 0: no warm start.
inline Real jkr_contact_radius(Real delta, const JkrConstants& c, Real a_guess) {
  const Real s = jkr_root_s(delta, c, a_guess);
  return c.a0 * s * s;
}

/// Elastic JKR normal force (repulsive positive) for contact radius a.
inline Real jkr_force(Real a, const JkrConstants& c) {
  return c.F_c * jkr_force_ratio(a / c.a0);
}

/// Work of the elastic JKR force along the stable branch, in units of F_c δ_c:
/// ∫_{x1}^{x2} (F/F_c) d(δ/δ_c) with x = a/a0 (physics.md §4.3, derived). F/F_c = 4x³ - 4x^{3/2},
/// dδ/δ_c = 6^{1/3}(4x - (2/3)x^{-1/2}) dx; the product 16x⁴ - (56/3)x^{5/2} + (8/3)x has the
/// exact antiderivative below (a polynomial in √x).
inline Real jkr_work_ratio(Real x1, Real x2) {
  auto P = [](Real x) {
    const Real x2_ = x * x, sx = std::sqrt(x);
    return 16.0 / 5.0 * x2_ * x2_ * x - 16.0 / 3.0 * x2_ * x * sx + 4.0 / 3.0 * x2_;
  };
  return kCbrt6 * (P(x2) - P(x1));
}

/// Energy dissipated by one approach-separation cycle without damping, in units of F_c δ_c:
/// ΔE = -∫_{δ_break}^{0} F dδ along the unloading branch, with the break at x_break (6^{-2/3}
/// for Marshall's -δ_c; 2^{-2/3} for LAMMPS' rule).
inline Real jkr_cycle_energy_ratio(Real x_break) {
  return -jkr_work_ratio(x_break, kJkrX0);
}

/// Elastic sticking velocity V_s = sqrt(2ΔE/m*) (physics.md §4.3: 1.368 sqrt(F_c δ_c/m*)).
inline Real jkr_sticking_velocity(const JkrConstants& c, Real m_eff, Real x_break) {
  return std::sqrt(2.0 * jkr_cycle_energy_ratio(x_break) * c.F_c * c.delta_c / m_eff);
}

}  // namespace lbdem::dem::contact
