// Hertz normal contact without adhesion (physics.md §4.3 with γ = 0, §4.7).
#pragma once
#include <cmath>

#include "lbdem/core/real.hpp"

namespace lbdem::dem::contact {

/// Contact radius a = sqrt(R δ), δ ≥ 0.
inline Real hertz_contact_radius(Real delta, Real R) {
  return std::sqrt(R * delta);
}
/// F = (4/3) E a³ / R = (4/3) E sqrt(R) δ^{3/2} (repulsive positive).
inline Real hertz_force(Real a, Real R, Real E) {
  return 4.0 / 3.0 * E * a * a * a / R;
}

/// Exact Hertz collision duration for impact speed v (no damping):
/// t_c = 2 I (15/16)^{2/5} (m²/(R E² v))^{1/5}, I = Γ(7/5)Γ(1/2)/Γ(9/10) = 1.4716, i.e.
/// t_c = 2.8683 (m²/(R E² v))^{1/5} (physics.md §4.7 rounds the constant to 2.87).
inline Real hertz_collision_time(Real m, Real R, Real E, Real v) {
  static const Real c =
      2.0 * std::tgamma(1.4) * std::sqrt(kPi) / std::tgamma(0.9) * std::pow(15.0 / 16.0, 0.4);
  return c * std::pow(m * m / (R * E * E * v), 0.2);
}

}  // namespace lbdem::dem::contact
