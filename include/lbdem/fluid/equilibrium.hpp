// Second-order equilibrium (physics.md §2.2) and its Guo–Zhao porous form (§3.2), and the
// moments ρ = Σ f_i, j = Σ f_i c_i. Templates on the value type V (double or a SIMD vector).
#pragma once
#include "lbdem/fluid/simd.hpp"
#include "lbdem/fluid/unroll.hpp"

namespace lbdem::fluid {

/// ρ and j = Σ f_i c_i (no force shift).
template <class L, class V>
inline __attribute__((always_inline)) void moments(const V* f, V& rho, V& jx, V& jy, V& jz) {
  rho = f[0];
  jx = jy = jz = V{};
  static_for<L::Q>([&](auto ic) {
    constexpr int i = decltype(ic)::value;
    if constexpr (i > 0) rho += f[i];
    if constexpr (L::c[i][0] == 1)
      jx += f[i];
    else if constexpr (L::c[i][0] == -1)
      jx -= f[i];
    if constexpr (L::c[i][1] == 1)
      jy += f[i];
    else if constexpr (L::c[i][1] == -1)
      jy -= f[i];
    if constexpr (L::c[i][2] == 1)
      jz += f[i];
    else if constexpr (L::c[i][2] == -1)
      jz -= f[i];
  });
}

/// Shifted moments: with f̃_i = f_i − w_i, δρ = Σ f̃_i = ρ − 1 and j = Σ f̃_i c_i (Σ w c = 0).
/// Working with f̃ keeps round-off proportional to the deviation from rest (mass is then
/// conserved to ~1e-16 per step relative, and single precision stays accurate).
template <class L, class V>
inline __attribute__((always_inline)) void moments_shifted(const V* ft, V& drho, V& jx, V& jy,
                                                           V& jz) {
  moments<L>(ft, drho, jx, jy, jz);
}

template <class L, class V>
inline __attribute__((always_inline)) V usq_of(V ux, V uy, V uz) {
  if constexpr (L::D == 3)
    return ux * ux + uy * uy + uz * uz;
  else
    return ux * ux + uy * uy;
}

/// f_i^eq(ρ, u; ε) = w_i ρ [1 + c·u/cs² + (c·u)²/(2ε cs⁴) − u²/(2ε cs²)]; inv_eps = 1/ε
/// (1 for the plain fluid). physics.md §2.2 / §3.2. usq = |u|².
template <class L, int I, class V>
inline __attribute__((always_inline)) V equilibrium_i(V rho, V ux, V uy, V uz, V usq, V inv_eps) {
  if constexpr (L::c[I][0] == 0 && L::c[I][1] == 0 && L::c[I][2] == 0) {
    return L::w[I] * rho * (1.0 - inv_eps * (1.5 * usq));
  } else {
    const V cu = cdot_i<L, I>(ux, uy, uz);
    return L::w[I] * rho * (1.0 + 3.0 * cu + inv_eps * (4.5 * cu * cu - 1.5 * usq));
  }
}

/// f_i^eq − w_i = w_i [δρ + ρ (c·u/cs² + ((c·u)²/(2cs⁴) − u²/(2cs²))/ε)], ρ = 1 + δρ.
template <class L, int I, class V>
inline __attribute__((always_inline)) V equilibrium_shifted_i(V drho, V rho, V ux, V uy, V uz,
                                                              V usq, V inv_eps) {
  if constexpr (L::c[I][0] == 0 && L::c[I][1] == 0 && L::c[I][2] == 0) {
    return L::w[I] * (drho - rho * (inv_eps * (1.5 * usq)));
  } else {
    const V cu = cdot_i<L, I>(ux, uy, uz);
    return L::w[I] * (drho + rho * (3.0 * cu + inv_eps * (4.5 * cu * cu - 1.5 * usq)));
  }
}

template <class L>
inline void equilibrium(double rho, const double* u, double inv_eps, double* feq) {
  const double usq = usq_of<L>(u[0], u[1], u[2]);
  static_for<L::Q>([&](auto ic) {
    constexpr int i = decltype(ic)::value;
    feq[i] = equilibrium_i<L, i>(rho, u[0], u[1], u[2], usq, inv_eps);
  });
}

}  // namespace lbdem::fluid
