// One contact (particle-particle or particle-wall): the slots of physics.md §4.3-4.5 composed.
// The slot choice is a compile-time parameter (`Slots`), so a scene without adhesion, damping
// or friction does not pay for them; the solver dispatches once per sweep.
#pragma once
#include <cmath>

#include "lbdem/dem/contact/kernels/damping.hpp"
#include "lbdem/dem/contact/kernels/hertz.hpp"
#include "lbdem/dem/contact/kernels/jkr.hpp"
#include "lbdem/dem/contact/kernels/mindlin.hpp"
#include "lbdem/dem/contact/kernels/rolling.hpp"
#include "lbdem/dem/contact/kernels/twisting.hpp"
#include "lbdem/dem/particle_store.hpp"

namespace lbdem::dem::contact {

/// Which slots are active (compile time).
template <bool kJkr_, bool kDamp_, bool kTang_, bool kRoll_, bool kTwist_>
struct Slots {
  static constexpr bool kJkr = kJkr_, kDamp = kDamp_, kTang = kTang_, kRoll = kRoll_,
                        kTwist = kTwist_;
};

/// Material constants of one contact type, precomputed at setup (no mixing in the loop).
struct ContactMaterial {
  Real E = 0;                  ///< Pa, effective modulus E*
  Real G = 0;                  ///< Pa, effective shear modulus G*
  Real gamma = 0;              ///< J/m², surface energy per surface (0: Hertz)
  Real alpha = 0;              ///< -, Tsuji α(e)
  Real mu = 0;                 ///< -, sliding friction coefficient
  Real xi_r_crit = 0;          ///< m, critical rolling displacement
  Real twist_cap = 2.0 / 3.0;  ///< -, c in M_T,crit = c a F_crit
  Real break_ratio = -1;       ///< δ_break/δ_c: -1 (Marshall) or -0.4807 (LAMMPS)
};

/// Geometry and kinematics of one contact at this step. n points from i to the partner.
struct ContactGeom {
  V3 n;
  Real delta = 0;         ///< m, overlap (r_i + r_j - distance)
  V3 v_rel;               ///< m/s, v_i - v_j + (r_i ω_i + r_j ω_j) × n (contact-point slip of i)
  V3 w_rel;               ///< rad/s, ω_i - ω_j
  Real R = 0;             ///< m, R*
  Real m = 0;             ///< kg, m*
  Real r_i = 0, r_j = 0;  ///< m, branch lengths for the torques
  JkrConstants jkr;       ///< for R* (only with adhesion)
};

struct ContactOut {
  V3 F_i;         ///< N, force on i (the partner gets -F_i)
  V3 T_i, T_j;    ///< N m, torques on i and on the partner
  V3 nxF;         ///< N, n × F_t: sliding torques are T_i = r_i n×F_t, T_j = r_j n×F_t
  Real F_n = 0;   ///< N, normal force (elastic + damping), repulsive positive
  Real F_ne = 0;  ///< N, elastic normal force
  Real F_t = 0;   ///< N, magnitude of the tangential force
  Real a = 0;     ///< m, contact radius
};

/// Evaluate the contact; returns false (and leaves `out` untouched) when there is none. The
/// JKR hysteresis (§4.3): a contact forms at δ ≥ 0 and persists until δ ≤ break_ratio·δ_c.
template <class S>
inline bool evaluate_contact(const ContactGeom& g, const ContactMaterial& mat, ContactHistory& h,
                             Real dt, ContactOut& out) {
  Real a, F_ne, F_c = 0;
  if constexpr (S::kJkr) {
    if (!h.active) {
      if (g.delta < 0) return false;
      h.active = 1;
      h.a = 0;
    } else if (g.delta <= mat.break_ratio * g.jkr.delta_c * (1.0 - 1e-12)) {
      h = ContactHistory{};
      return false;
    }
    a = jkr_contact_radius(g.delta, g.jkr, h.a);
    F_c = g.jkr.F_c;
    F_ne = jkr_force(a, g.jkr);
  } else {
    if (g.delta <= 0) {
      if (h.active) h = ContactHistory{};
      return false;
    }
    h.active = 1;
    a = hertz_contact_radius(g.delta, g.R);
    F_ne = hertz_force(a, g.R, mat.E);
  }
  h.a = a;
  const Real v_n = dot(g.v_rel, g.n);  // approach positive
  Real eta = 0, F_n = F_ne;
  if constexpr (S::kDamp) {
    eta = tsuji_eta(mat.alpha, g.m, mat.E, a);
    F_n += eta * v_n;
  }
  out.F_i = -F_n * g.n;
  out.T_i = V3{};
  out.T_j = V3{};
  out.nxF = V3{};
  out.F_n = F_n;
  out.F_ne = F_ne;
  out.F_t = 0;
  out.a = a;
  [[maybe_unused]] const Real F_crit = mat.mu * std::fabs(F_ne + 2.0 * F_c);
  [[maybe_unused]] const Real k_t = 8.0 * mat.G * a;
  if constexpr (S::kTang) {
    const V3 vt = g.v_rel - v_n * g.n;
    V3 xs{h.xs[0], h.xs[1], h.xs[2]};
    const V3 Ft = mindlin_force(xs, g.n, vt, k_t, eta, F_crit, dt);
    h.xs[0] = xs.x, h.xs[1] = xs.y, h.xs[2] = xs.z;
    out.F_i += Ft;
    const V3 nxF = cross(g.n, Ft);
    out.nxF = nxF;
    out.T_i = g.r_i * nxF;
    out.T_j = g.r_j * nxF;
    out.F_t = norm(Ft);
  }
  if constexpr (S::kRoll) {
    const Real x = a / g.jkr.a0;
    const Real k_r = 4.0 * F_c * x * std::sqrt(x);
    V3 xr{h.xr[0], h.xr[1], h.xr[2]};
    const V3 M =
        rolling_torque(xr, g.n, rolling_velocity(g.R, g.w_rel, g.n), k_r, mat.xi_r_crit, dt);
    h.xr[0] = xr.x, h.xr[1] = xr.y, h.xr[2] = xr.z;
    out.T_i += M;
    out.T_j -= M;
  }
  if constexpr (S::kTwist) {
    const Real M = twisting_torque(h.xt, dot(g.w_rel, g.n), 0.5 * k_t * a * a, 0.5 * eta * a * a,
                                   mat.twist_cap * a * F_crit, dt);
    out.T_i += M * g.n;
    out.T_j -= M * g.n;
  }
  return true;
}

}  // namespace lbdem::dem::contact
