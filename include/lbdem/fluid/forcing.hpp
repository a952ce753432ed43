// Guo forcing (physics.md §2.4) in its Guo–Zhao porous form (§3.2), and the implicit
// velocity that makes any Darcy/Forchheimer resistance stable.
#pragma once
#include "lbdem/fluid/simd.hpp"
#include "lbdem/fluid/unroll.hpp"

namespace lbdem::fluid {

/// Antisymmetric (odd) part of the Guo source for direction I, without the (1 − ω/2) factor:
/// S⁻_i = w_i ρ c_i·a / cs², with a the acceleration (force density = ρ a).
template <class L, int I, class V>
inline __attribute__((always_inline)) V guo_source_odd(V rho, V ax, V ay, V az) {
  return (L::w[I] * 3.0) * rho * cdot_i<L, I>(ax, ay, az);
}

/// Symmetric (even) part: S⁺_i = w_i ρ [(c_i·a)(c_i·u) − cs² a·u] / (ε cs⁴); au = a·u.
template <class L, int I, class V>
inline __attribute__((always_inline)) V guo_source_even(V rho, V ux, V uy, V uz, V ax, V ay, V az,
                                                        V au, V inv_eps) {
  if constexpr (L::c[I][0] == 0 && L::c[I][1] == 0 && L::c[I][2] == 0) {
    return L::w[I] * rho * inv_eps * (-3.0 * au);
  } else {
    const V ca = cdot_i<L, I>(ax, ay, az);
    const V cu = cdot_i<L, I>(ux, uy, uz);
    return L::w[I] * rho * inv_eps * (9.0 * ca * cu - 3.0 * au);
  }
}

/// Full Guo source S_i = S⁺_i + S⁻_i (no relaxation prefactor), for tests and boundaries.
template <class L>
inline void guo_source(double rho, const double* u, const double* a, double inv_eps, double* s) {
  const double au = a[0] * u[0] + a[1] * u[1] + a[2] * u[2];
  static_for<L::Q>([&](auto ic) {
    constexpr int i = decltype(ic)::value;
    s[i] = guo_source_odd<L, i>(rho, a[0], a[1], a[2]) +
           guo_source_even<L, i>(rho, u[0], u[1], u[2], a[0], a[1], a[2], au, inv_eps);
  });
}

/// Guo–Zhao implicit velocity (physics.md §3.2): with v = j/ρ + ε G/2,
/// u = v / (c0 + sqrt(c0² + c1 |v|)), c0 = (1 + lin/2)/2, c1 = quad/2, where lin = εν/K and
/// quad = ε F_ε/√K (lattice units). Returns the factor u/v.
template <class V>
inline __attribute__((always_inline)) V porous_velocity_factor(V vmag, V lin, V quad) {
  const V c0 = 0.5 * (1.0 + 0.5 * lin);
  const V c1 = 0.5 * quad;
  return 1.0 / (c0 + simd::vsqrt(c0 * c0 + c1 * vmag));
}

}  // namespace lbdem::fluid
