// Normal dissipation (physics.md §4.4): dashpot η_N = α(e) sqrt(m* k_N), k_N = (4/3) E* a,
// α(e) the Tsuji et al. fit [TS92] (as in LAMMPS' `damping tsuji`).
#pragma once
#include <cmath>

#include "lbdem/core/real.hpp"

namespace lbdem::dem::contact {

/// α(e) = 1.2728 - 4.2783e + 11.087e² - 22.348e³ + 27.467e⁴ - 18.022e⁵ + 4.8218e⁶.
/// Note α(1) = 3e-4, not 0: lbdem switches damping off altogether when e = 1.
inline Real tsuji_alpha(Real e) {
  return 1.2728 +
         e * (-4.2783 + e * (11.087 + e * (-22.348 + e * (27.467 + e * (-18.022 + e * 4.8218)))));
}

/// η_N = α sqrt(m* (4/3) E* a).
inline Real tsuji_eta(Real alpha, Real m_eff, Real E, Real a) {
  return alpha * std::sqrt(m_eff * 4.0 / 3.0 * E * a);
}

}  // namespace lbdem::dem::contact
