// Inlet kernels of the particle injector (physics.md §1.4, §1.6 item 4, §4.6): the mean-flux
// injection rate, the volumetric (3D) or areal (2D) flow rate through the inlet section by the
// midpoint rule, and the counter-based draw of a centre position in the insertion slab,
// flux-weighted (probability ∝ u_x) or uniform over the section. Pure functions: no deck, no
// store, no state; every random number is counter_uniform(seed, stream, key) (§4.9).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "lbdem/core/real.hpp"
#include "lbdem/dem/counter_rng.hpp"

namespace lbdem::dem::inlet {

/// The inlet section x = x_lo of a channel, duct or pipe: the box [lo, hi] in y (and z in 3D),
/// walls on the axes marked (the others are periodic); a pipe is the disk of radius R about
/// (yc, zc) instead.
struct Section {
  int dim = 2;
  bool pipe = false;
  Real lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool wall[3] = {false, true, false};  ///< y, z bounded by a wall (x unused)
  Real yc = 0, zc = 0, R = 0;           ///< pipe axis and radius
};

/// Volume of a sphere (3D) or area of a circle (2D) of radius r: the measure a solid fraction
/// is made of (2D: area fraction of circles, physics.md §1.6 item 4).
inline Real particle_measure(int dim, Real r) {
  return dim == 3 ? 4.0 / 3.0 * kPi * r * r * r : kPi * r * r;
}

/// Mean measure of particles with diameters uniform in [d(1 − p), d(1 + p)]:
/// 3D π/6 E[D³] = π/6 d³ (1 + p²); 2D π/4 E[D²] = π/4 d² (1 + p²/3).
inline Real mean_particle_measure(int dim, Real d, Real p) {
  return dim == 3 ? kPi / 6 * d * d * d * (1 + p * p) : kPi / 4 * d * d * (1 + p * p / 3);
}

/// Mean-flux injection rate f = φ Q / V̄_p (1/s): Q the flow rate through the section (3D m³/s,
/// 2D m²/s: Q₂ = ∫ u_x dy), V̄_p the mean particle measure. Pipe: 6φUR²/d³; 2D channel:
/// φUH/(πd²/4) (physics.md §1.4).
inline Real mean_flux_rate(Real phi, Real Q, Real mean_measure) {
  return phi * Q / mean_measure;
}

/// Flow rate through the section at plane x by the midpoint rule: 2D m cells across y; 3D a
/// rectangle on m × m cells, a pipe on m radial × 4m azimuthal cells (no staircase at the
/// wall). `ux(x, y, z)` is the axial velocity (m/s); negative values count. *u_max gets the
/// largest sampled u_x (the bound of the flux-weighted rejection draw).
template <class U>
Real section_flux(const Section& s, Real x, U&& ux, int m, Real* u_max) {
  Real q = 0, umax = 0;
  if (s.dim == 2) {
    const Real h = (s.hi[1] - s.lo[1]) / m;
    for (int j = 0; j < m; ++j) {
      const Real u = ux(x, s.lo[1] + (j + 0.5) * h, 0.0);
      q += u * h;
      umax = std::max(umax, u);
    }
  } else if (s.pipe) {
    const int mt = 4 * m;
    const Real hr = s.R / m, ht = 2 * kPi / mt;
    for (int i = 0; i < m; ++i) {
      const Real rho = (i + 0.5) * hr;
      Real ring = 0;
      for (int k = 0; k < mt; ++k) {
        const Real t = (k + 0.5) * ht;
        const Real u = ux(x, s.yc + rho * std::cos(t), s.zc + rho * std::sin(t));
        ring += u;
        umax = std::max(umax, u);
      }
      q += ring * rho * hr * ht;
    }
  } else {
    const Real hy = (s.hi[1] - s.lo[1]) / m, hz = (s.hi[2] - s.lo[2]) / m;
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k) {
        const Real u = ux(x, s.lo[1] + (j + 0.5) * hy, s.lo[2] + (k + 0.5) * hz);
        q += u * hy * hz;
        umax = std::max(umax, u);
      }
  }
  if (u_max) *u_max = umax;
  return q;
}

/// Moments of u_x over the centres a particle of radius r can take (distance ≥ r from every
/// wall), midpoint rule as section_flux: area A (2D: length), flux Q_c = ∫u dA and ∫dA/u (u > 0).
struct CentreMoments {
  Real area = 0, flux = 0, inv_u = 0;
};

/// The steady count per unit length follows from flux balance (physics.md §4.6): flux-weighted
/// injection at rate f fills the centres' section uniformly at f/Q_c per volume, so
/// N/L = f A / Q_c; uniform injection gives N/L = f (∫dA/u)/A (slow near-wall particles).
template <class U>
CentreMoments centre_moments(const Section& s, Real x, U&& ux, int m, Real r) {
  CentreMoments c;
  auto add = [&](Real u, Real dA) {
    c.area += dA;
    c.flux += u * dA;
    if (u > 0) c.inv_u += dA / u;
  };
  if (s.dim == 2) {
    const Real lo = s.lo[1] + (s.wall[1] ? r : 0), hi = s.hi[1] - (s.wall[1] ? r : 0);
    const Real h = (hi - lo) / m;
    for (int j = 0; j < m; ++j) add(ux(x, lo + (j + 0.5) * h, 0.0), h);
  } else if (s.pipe) {
    const int mt = 4 * m;
    const Real Rc = s.R - r, hr = Rc / m, ht = 2 * kPi / mt;
    for (int i = 0; i < m; ++i) {
      const Real rho = (i + 0.5) * hr;
      for (int k = 0; k < mt; ++k) {
        const Real t = (k + 0.5) * ht;
        add(ux(x, s.yc + rho * std::cos(t), s.zc + rho * std::sin(t)), rho * hr * ht);
      }
    }
  } else {
    Real lo[3], hi[3];
    for (int a = 1; a < 3; ++a)
      lo[a] = s.lo[a] + (s.wall[a] ? r : 0), hi[a] = s.hi[a] - (s.wall[a] ? r : 0);
    const Real hy = (hi[1] - lo[1]) / m, hz = (hi[2] - lo[2]) / m;
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k)
        add(ux(x, lo[1] + (j + 0.5) * hy, lo[2] + (k + 0.5) * hz), hy * hz);
  }
  return c;
}

/// Can a particle of radius r have its centre at (y, z) (3D; z ignored in 2D)? Distance to
/// every wall at least r: flat walls on the marked axes, the pipe's cylinder.
inline bool centre_inside(const Section& s, Real y, Real z, Real r) {
  if (s.pipe) {
    const Real dy = y - s.yc, dz = z - s.zc;
    return std::sqrt(dy * dy + dz * dz) + r <= s.R;
  }
  const Real c[3] = {0, y, z};
  for (int a = 1; a < s.dim; ++a) {
    if (c[a] < s.lo[a] || c[a] > s.hi[a]) return false;
    if (s.wall[a] && (c[a] - r < s.lo[a] || c[a] + r > s.hi[a])) return false;
  }
  return true;
}

/// Random streams of the injector (distinct from the initial fill's 11, 21-23, 31-33).
enum Stream : std::uint64_t { kRadius = 41, kAxial = 42, kCrossY = 43, kCrossZ = 44, kAccept = 45 };

/// Counter key of (serial, attempt, trial): serial < 2^36, attempt < 2^20, trial < 2^8 (a run
/// of 6.9·10^10 particles, 10^6 tries of one particle, 256 rejection trials).
inline std::uint64_t draw_key(std::uint64_t serial, std::uint64_t attempt, std::uint64_t trial) {
  return (serial << 28) ^ ((attempt & 0xfffff) << 8) ^ (trial & 0xff);
}

/// Largest number of rejection trials per attempt (acceptance ≥ 0.39 for a pipe's parabola:
/// all 256 fail with probability < 1e-50).
inline constexpr int kMaxTrials = 256;

/// Draw the centre of particle `serial` (radius r), try `attempt`: x uniform in
/// [x_lo + r, x_lo + r + slab] (the particle lies fully behind the inlet plane x_lo, its rear
/// at most `slab` behind it); (y, z) uniform over the centres the walls allow, accepted with
/// probability u_x/u_bound when `flux` (flux-weighted: the steady concentration is then
/// uniform, physics.md §4.6), u_x ≤ 0 never. False when every trial was rejected.
template <class U>
bool draw_centre(const Section& s, std::uint64_t seed, std::uint64_t serial, std::uint64_t attempt,
                 Real x_lo, Real slab, Real r, bool flux, Real u_bound, U&& ux, Real out[3]) {
  Real blo[3] = {0, s.lo[1], s.lo[2]}, bhi[3] = {0, s.hi[1], s.hi[2]};
  if (s.pipe) {
    blo[1] = s.yc - (s.R - r), bhi[1] = s.yc + (s.R - r);
    blo[2] = s.zc - (s.R - r), bhi[2] = s.zc + (s.R - r);
  } else {
    for (int a = 1; a < 3; ++a)
      if (s.wall[a]) blo[a] += r, bhi[a] -= r;
  }
  for (int t = 0; t < kMaxTrials; ++t) {
    const std::uint64_t key = draw_key(serial, attempt, static_cast<std::uint64_t>(t));
    out[0] = x_lo + r + slab * counter_uniform(seed, kAxial, key);
    out[1] = blo[1] + (bhi[1] - blo[1]) * counter_uniform(seed, kCrossY, key);
    out[2] = s.dim == 3 ? blo[2] + (bhi[2] - blo[2]) * counter_uniform(seed, kCrossZ, key) : 0.0;
    if (!centre_inside(s, out[1], out[2], r)) continue;
    if (!flux) return true;
    const Real u = ux(out[0], out[1], out[2]);
    if (u > 0 && counter_uniform(seed, kAccept, key) * u_bound < u) return true;
  }
  return false;
}

/// Radius of particle `serial`: uniform diameter in [d(1 − p), d(1 + p)] (as the fill).
inline Real draw_radius(std::uint64_t seed, std::uint64_t serial, Real d, Real p) {
  return p > 0 ? 0.5 * d * (1 + p * (2 * counter_uniform(seed, kRadius, serial) - 1)) : 0.5 * d;
}

}  // namespace lbdem::dem::inlet
