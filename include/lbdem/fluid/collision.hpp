// Collision operators as small policy structs (physics.md §2.3) and the cell update that
// combines moments, the half-force-shifted (or Guo–Zhao implicit) velocity, the equilibrium,
// Guo forcing split into its symmetric/antisymmetric parts (§2.4) and the relaxation.
// Everything is chosen at compile time: no branch on lattice, collision or feature per cell.
// V is double (one cell) or simd::VecD (W cells at once).
#pragma once
#include "lbdem/fluid/equilibrium.hpp"
#include "lbdem/fluid/forcing.hpp"

namespace lbdem::fluid {

/// BGK: f* = f − ω (f − f^eq) + (1 − ω/2) S.
struct Bgk {
  double omega = 1;
};

/// TRT: ω⁺ = 1/τ⁺ relaxes the even part, ω⁻ = 1/τ⁻ the odd part; Λ = (τ⁺−½)(τ⁻−½).
struct Trt {
  double omega_p = 1, omega_m = 1;
  static Trt from_tau_magic(double tau_p, double magic) {
    const double tau_m = 0.5 + magic / (tau_p - 0.5);
    return {1.0 / tau_p, 1.0 / tau_m};
  }
};

/// Which physics a sweep carries (each combination is its own instantiation).
enum class Feature { kPlain, kForce, kPorous };

/// Per-cell porous coefficients (Guo–Zhao, lattice units); ignored by non-porous sweeps.
template <class V = double>
struct PorousCell {
  V eps = simd::splat<V>(1.0), lin = V{}, quad = V{};  ///< ε, εν/K, εF_ε/√K
};

/// Density and velocity of a cell from its shifted populations f̃ = f − w: u is the
/// half-force-shifted velocity (Guo) or the Guo–Zhao implicit one; a is the total acceleration
/// acting (force density ρa); drho = ρ − 1.
template <class L, Feature kF, class V>
inline __attribute__((always_inline)) void cell_velocity(const V* ft, const double* G,
                                                         const PorousCell<V>& p, V& drho, V& rho,
                                                         V* u, V* a) {
  V jx, jy, jz;
  moments_shifted<L>(ft, drho, jx, jy, jz);
  rho = 1.0 + drho;
  const V inv_rho = 1.0 / rho;
  if constexpr (kF == Feature::kPorous) {
    // physics.md §3.2: v = j/ρ + ε G/2; u = v/(c0 + sqrt(c0² + c1|v|)).
    const V vx = jx * inv_rho + (0.5 * G[0]) * p.eps;
    const V vy = jy * inv_rho + (0.5 * G[1]) * p.eps;
    V vz = V{};
    if constexpr (L::D == 3) vz = jz * inv_rho + (0.5 * G[2]) * p.eps;
    const V vmag = simd::vsqrt(usq_of<L>(vx, vy, vz));
    const V fac = porous_velocity_factor(vmag, p.lin, p.quad);
    u[0] = fac * vx;
    u[1] = fac * vy;
    u[2] = fac * vz;
    const V drag = p.lin + p.quad * (fac * vmag);
    a[0] = G[0] * p.eps - drag * u[0];
    a[1] = G[1] * p.eps - drag * u[1];
    a[2] = V{};
    if constexpr (L::D == 3) a[2] = G[2] * p.eps - drag * u[2];
  } else if constexpr (kF == Feature::kForce) {
    u[0] = jx * inv_rho + 0.5 * G[0];
    u[1] = jy * inv_rho + 0.5 * G[1];
    u[2] = V{};
    if constexpr (L::D == 3) u[2] = jz * inv_rho + 0.5 * G[2];
    a[0] = simd::splat<V>(G[0]);
    a[1] = simd::splat<V>(G[1]);
    a[2] = simd::splat<V>(L::D == 3 ? G[2] : 0.0);
  } else {
    u[0] = jx * inv_rho;
    u[1] = jy * inv_rho;
    u[2] = V{};
    if constexpr (L::D == 3) u[2] = jz * inv_rho;
    a[0] = a[1] = a[2] = V{};
  }
}

/// One collision on shifted populations: f̃ (pre-collision) → f̃o (post-collision), f̃ = f − w.
template <class L, class Coll, Feature kF, class V>
inline __attribute__((always_inline)) void collide(const V* f, V* fo, const Coll& coll,
                                                   const double* G, const PorousCell<V>& p) {
  V drho, rho, u[3], a[3];
  cell_velocity<L, kF>(f, G, p, drho, rho, u, a);
  V inv_eps = simd::splat<V>(1.0);
  if constexpr (kF == Feature::kPorous) inv_eps = 1.0 / p.eps;
  constexpr bool kSrc = kF != Feature::kPlain;
  const V usq = usq_of<L>(u[0], u[1], u[2]);
  V au = V{};
  if constexpr (kSrc) {
    au = a[0] * u[0] + a[1] * u[1];
    if constexpr (L::D == 3) au += a[2] * u[2];
  }
  if constexpr (std::is_same_v<Coll, Bgk>) {
    const double om = coll.omega;
    const double sf = 1.0 - 0.5 * om;
    static_for<L::Q>([&](auto ic) {
      constexpr int i = decltype(ic)::value;
      const V feq = equilibrium_shifted_i<L, i>(drho, rho, u[0], u[1], u[2], usq, inv_eps);
      V r = f[i] - om * (f[i] - feq);
      if constexpr (kSrc) {
        if constexpr (i == 0)
          r += sf * guo_source_even<L, i>(rho, u[0], u[1], u[2], a[0], a[1], a[2], au, inv_eps);
        else
          r += sf * (guo_source_even<L, i>(rho, u[0], u[1], u[2], a[0], a[1], a[2], au, inv_eps) +
                     guo_source_odd<L, i>(rho, a[0], a[1], a[2]));
      }
      fo[i] = r;
    });
  } else {
    const double op = coll.omega_p, om = coll.omega_m;
    const double sp = 1.0 - 0.5 * op, sm = 1.0 - 0.5 * om;
    {  // rest population: even only
      const V feq = equilibrium_shifted_i<L, 0>(drho, rho, u[0], u[1], u[2], usq, inv_eps);
      V r = f[0] - op * (f[0] - feq);
      if constexpr (kSrc)
        r += sp * guo_source_even<L, 0>(rho, u[0], u[1], u[2], a[0], a[1], a[2], au, inv_eps);
      fo[0] = r;
    }
    static_for<L::Q>([&](auto ic) {
      constexpr int i = decltype(ic)::value;
      constexpr int k = L::opp[i];
      if constexpr (i != 0 && i < k) {
        // even/odd parts over the pair (i, ī), the equilibrium split directly (§2.2):
        // f^eq+ − w = w [δρ + ρ((c·u)²/(2cs⁴) − u²/(2cs²))/ε], f^eq− = w ρ c·u/cs²
        const V cu = cdot_i<L, i>(u[0], u[1], u[2]);
        const V ep = L::w[i] * (drho + rho * (inv_eps * (4.5 * cu * cu - 1.5 * usq)));
        const V em = (3.0 * L::w[i]) * (rho * cu);
        const V fp = 0.5 * (f[i] + f[k]), fm = 0.5 * (f[i] - f[k]);
        const V rp = op * (fp - ep), rm = om * (fm - em);
        V ri = f[i] - rp - rm, rk = f[k] - rp + rm;
        if constexpr (kSrc) {
          const V s_even =
              sp * guo_source_even<L, i>(rho, u[0], u[1], u[2], a[0], a[1], a[2], au, inv_eps);
          const V s_odd = sm * guo_source_odd<L, i>(rho, a[0], a[1], a[2]);
          ri += s_even + s_odd;
          rk += s_even - s_odd;
        }
        fo[i] = ri;
        fo[k] = rk;
      }
    });
  }
}

}  // namespace lbdem::fluid
