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

/// Which physics a sweep carries (each combination is its own instantiation). kCoupled is
/// Guo–Zhao with a moving fluid fraction and the particle exchange of the coupling module
/// (physics.md §3.2 "moving particles", §5.8): per node ε, the implicit drag coefficient
/// kb = β/ε and an explicit force density f.
enum class Feature { kPlain, kForce, kPorous, kCoupled };

/// Per-cell porous coefficients (Guo–Zhao, lattice units); ignored by non-porous sweeps.
/// kPorous: lin = εν/K, quad = εF_ε/√K (accelerations per velocity). kCoupled: lin = kb = β/ε
/// (force density per superficial velocity), f = explicit force density (β v̄_p + extras).
template <class V = double>
struct PorousCell {
  V eps = simd::splat<V>(1.0), lin = V{}, quad = V{};
  V fx = V{}, fy = V{}, fz = V{};
};

/// Density and velocity of a cell from its shifted populations f̃ = f − w: u is the
/// half-force-shifted velocity (Guo) or the Guo–Zhao implicit one; a is the total acceleration
/// acting (force density ρa); drho = ρ − 1.
template <class L, Feature kF, class V>
inline __attribute__((always_inline)) void velocity_from_moments(V drho, V jx, V jy, V jz,
                                                                 const double* G,
                                                                 const PorousCell<V>& p, V& rho,
                                                                 V* u, V* a) {
  rho = 1.0 + drho;
  const V inv_rho = 1.0 / rho;
  if constexpr (kF == Feature::kCoupled) {
    // physics.md §3.2 with particles: ρu = j + ½(ρεG + f − kb·u) solved for u (implicit in the
    // drag, stable for any β); the force density acting is ρa = ρεG + f − kb·u.
    const V inv_den = 1.0 / (rho + 0.5 * p.lin);
    u[0] = (jx + 0.5 * (rho * (G[0] * p.eps) + p.fx)) * inv_den;
    u[1] = (jy + 0.5 * (rho * (G[1] * p.eps) + p.fy)) * inv_den;
    u[2] = V{};
    if constexpr (L::D == 3) u[2] = (jz + 0.5 * (rho * (G[2] * p.eps) + p.fz)) * inv_den;
    a[0] = G[0] * p.eps + (p.fx - p.lin * u[0]) * inv_rho;
    a[1] = G[1] * p.eps + (p.fy - p.lin * u[1]) * inv_rho;
    a[2] = V{};
    if constexpr (L::D == 3) a[2] = G[2] * p.eps + (p.fz - p.lin * u[2]) * inv_rho;
  } else if constexpr (kF == Feature::kPorous) {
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

/// Per-cell terms shared by every collision: 1/ε (1 without porosity), u² and a·u (0 when
/// there is no source).
template <class V>
struct CellTerms {
  V inv_eps, usq, au;
};

template <class L, Feature kF, class V>
inline __attribute__((always_inline)) CellTerms<V> cell_terms(const V* u, const V* a,
                                                              const PorousCell<V>& p) {
  CellTerms<V> t{simd::splat<V>(1.0), usq_of<L>(u[0], u[1], u[2]), V{}};
  if constexpr (kF == Feature::kPorous || kF == Feature::kCoupled) t.inv_eps = 1.0 / p.eps;
  if constexpr (kF != Feature::kPlain) {
    t.au = a[0] * u[0] + a[1] * u[1];
    if constexpr (L::D == 3) t.au += a[2] * u[2];
  }
  return t;
}

template <class L, Feature kF, class V>
inline __attribute__((always_inline)) void cell_velocity(const V* ft, const double* G,
                                                         const PorousCell<V>& p, V& drho, V& rho,
                                                         V* u, V* a) {
  V jx, jy, jz;
  moments_shifted<L>(ft, drho, jx, jy, jz);
  velocity_from_moments<L, kF>(drho, jx, jy, jz, G, p, rho, u, a);
}

template <class L, Feature kF, class V, class Ld, class St, class OnU>
inline __attribute__((always_inline)) void collide_trt_pairs(Ld&& ld, St&& st, const Trt& coll,
                                                             const double* G,
                                                             const PorousCell<V>& p, OnU&& on_u);

/// No use for the cell's velocity (collide_trt_pairs, collide).
struct IgnoreVelocity {
  template <class V>
  void operator()(const V*) const {}
};

/// One collision on shifted populations: f̃ (pre-collision) → f̃o (post-collision), f̃ = f − w.
/// TRT is the pair form of the fused sweep (collide_trt_pairs), so there is one TRT operator.
/// on_u(u) sees the velocity the collision used (the coupling's interval sums).
template <class L, class Coll, Feature kF, class V, class OnU = IgnoreVelocity>
inline __attribute__((always_inline)) void collide(const V* f, V* fo, const Coll& coll,
                                                   const double* G, const PorousCell<V>& p,
                                                   OnU&& on_u = {}) {
  if constexpr (!std::is_same_v<Coll, Bgk>) {
    collide_trt_pairs<L, kF, V>([&](auto qc) { return f[decltype(qc)::value]; },
                                [&](auto qc, V v) { fo[decltype(qc)::value] = v; }, coll, G, p,
                                on_u);
  } else {
    V drho, rho, u[3], a[3];
    cell_velocity<L, kF>(f, G, p, drho, rho, u, a);
    on_u(static_cast<const V*>(u));
    const auto [inv_eps, usq, au] = cell_terms<L, kF>(u, a, p);
    constexpr bool kSrc = kF != Feature::kPlain;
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
  }
}

/// TRT in the pair (±) form for the fused sweep, reading populations through ld(q) and writing
/// them through st(q, v) (q an integral_constant). Two passes keep few vectors live: the
/// moments come from pair sums/differences f_i ± f_ī (two accumulators each: short dependency
/// chains), and the relaxation reloads each pair (cheap L1 hits) instead of keeping all Q
/// populations in registers. Its arithmetic order is fixed at compile time (results do not
/// depend on the thread count).
template <class L, Feature kF, class V, class Ld, class St, class OnU>
inline __attribute__((always_inline)) void collide_trt_pairs(Ld&& ld, St&& st, const Trt& coll,
                                                             const double* G,
                                                             const PorousCell<V>& p, OnU&& on_u) {
  V r0 = ld(std::integral_constant<int, 0>{}), r1 = V{};
  V jx0 = V{}, jx1 = V{}, jy0 = V{}, jy1 = V{}, jz0 = V{}, jz1 = V{};
  int np = 0, nx = 0, ny = 0, nz = 0;
  (void)np, (void)nx, (void)ny, (void)nz;
  static_for<L::Q>([&](auto ic) {
    constexpr int i = decltype(ic)::value;
    constexpr int k = L::opp[i];
    if constexpr (i != 0 && i < k) {
      const V fi = ld(ic), fk = ld(std::integral_constant<int, k>{});
      const V sum = fi + fk, dif = fi - fk;
      // alternate accumulators by the pair's rank (compile-time pattern via counters)
      if (np++ & 1)
        r1 += sum;
      else
        r0 += sum;
      auto acc = [&](auto comp, V& a0, V& a1, int& cnt) {
        constexpr int c = L::c[i][decltype(comp)::value];
        if constexpr (c != 0) {
          const V t = c > 0 ? dif : -dif;
          if (cnt++ & 1)
            a1 += t;
          else
            a0 += t;
        }
      };
      acc(std::integral_constant<int, 0>{}, jx0, jx1, nx);
      acc(std::integral_constant<int, 1>{}, jy0, jy1, ny);
      acc(std::integral_constant<int, 2>{}, jz0, jz1, nz);
    }
  });
  const V drho = r0 + r1;
  // compiler barrier: pass 2 reloads the populations (L1 hits) instead of keeping pass 1's
  // Q vectors live in registers or spilled to the stack
  asm volatile("" ::: "memory");
  V rho, u[3], a[3];
  velocity_from_moments<L, kF>(drho, jx0 + jx1, jy0 + jy1, jz0 + jz1, G, p, rho, u, a);
  on_u(static_cast<const V*>(u));
  const auto [inv_eps, usq, au] = cell_terms<L, kF>(u, a, p);
  constexpr bool kSrc = kF != Feature::kPlain;
  const double op = coll.omega_p, om = coll.omega_m;
  const double sp = 1.0 - 0.5 * op, sm = 1.0 - 0.5 * om;
  {  // rest population: even only
    const V f0 = ld(std::integral_constant<int, 0>{});
    const V feq = equilibrium_shifted_i<L, 0>(drho, rho, u[0], u[1], u[2], usq, inv_eps);
    V r = f0 - op * (f0 - feq);
    if constexpr (kSrc)
      r += sp * guo_source_even<L, 0>(rho, u[0], u[1], u[2], a[0], a[1], a[2], au, inv_eps);
    st(std::integral_constant<int, 0>{}, r);
  }
  // Moving pairs, with the relaxation rates folded into the equilibrium and source terms
  // (same operator, fewer operations per pair):
  //   even  A = ω⁺ f^eq+ + (1 − ω⁺/2) S⁺ − ω⁺ (f_i + f_ī)/2
  //           = w [ω⁺ δρ + (ρ/ε)(c·u (4.5 ω⁺ c·u + 9 (1 − ω⁺/2) c·a) − E)] − ω⁺ (f_i + f_ī)/2,
  //           E = 1.5 ω⁺ u² + 3 (1 − ω⁺/2) a·u;
  //   odd   B = ω⁻ f^eq− + (1 − ω⁻/2) S⁻ − ω⁻ (f_i − f_ī)/2
  //           = 3w ρ (ω⁻ c·u + (1 − ω⁻/2) c·a) − ω⁻ (f_i − f_ī)/2;
  //   f_i* = f_i + A + B, f_ī* = f_ī + A − B.
  const V rie = rho * inv_eps;
  const V d0 = op * drho;
  V e1 = (1.5 * op) * usq;
  if constexpr (kSrc) e1 += (3.0 * sp) * au;
  const double hp = 0.5 * op, hm = 0.5 * om;
  static_for<L::Q>([&](auto ic) {
    constexpr int i = decltype(ic)::value;
    constexpr int k = L::opp[i];
    if constexpr (i != 0 && i < k) {
      const V fi = ld(ic), fk = ld(std::integral_constant<int, k>{});
      const V cu = cdot_i<L, i>(u[0], u[1], u[2]);
      V pe = (4.5 * op) * cu, po = om * cu;
      if constexpr (kSrc) {
        const V ca = cdot_i<L, i>(a[0], a[1], a[2]);
        pe += (9.0 * sp) * ca;
        po += sm * ca;
      }
      const V A = L::w[i] * (d0 + rie * (cu * pe - e1)) - hp * (fi + fk);
      const V B = (3.0 * L::w[i]) * (rho * po) - hm * (fi - fk);
      st(ic, fi + (A + B));
      st(std::integral_constant<int, k>{}, fk + (A - B));
    }
  });
}

}  // namespace lbdem::fluid
