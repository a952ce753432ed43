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
#include "lbdem/dem/contact/kernels/sjkr.hpp"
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
  /// J/m³, SJKR cohesion energy density k (sjkr.hpp): −k·A added to the Hertz force while
  /// overlapping; 0: none. Used by the Hertz law only (the JKR law has its own adhesion).
  Real k_coh = 0;
  /// JKR: locate contact onset and break inside the step and correct the step's impulse for
  /// the force jump there (`jkr_onset_force`, `jkr_break_force`); false: the plain
  /// velocity-Verlet evaluation.
  bool locate = false;
  /// Normal dashpot on the predicted velocity at t^{n+1} (ContactGeom::v_damp); false: on the
  /// half-step velocity.
  bool predict = false;
};

/// Geometry and kinematics of one contact at this step. n points from i to the partner.
struct ContactGeom {
  V3 n;
  Real delta = 0;         ///< m, overlap (r_i + r_j - distance)
  V3 v_rel;               ///< m/s, v_i - v_j + (r_i ω_i + r_j ω_j) × n (contact-point slip of i)
  V3 w_rel;               ///< rad/s, ω_i - ω_j
  Real R = 0;             ///< m, R*
  Real m = 0;             ///< kg, m*
  Real r_i = 0, r_j = 0;  ///< m, branch lengths for the torques (the radii; r_j = 0: a wall)
  JkrConstants jkr;       ///< for R* (only with adhesion)
  /// m/s, approach speed the normal dashpot uses when the material's `predict` is set (the
  /// predictor 2v^{n+1/2} - v^n of both partners along n: the dashpot force belongs to
  /// t^{n+1}, while v_rel is the half-step velocity); otherwise it uses v_rel·n (as LAMMPS).
  Real v_damp = 0;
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

/// Contact events of the JKR law (docs/dem.md, "Contact events"). The JKR force jumps where a
/// contact forms (δ = 0, to -8/9 F_c on the loading branch) and where it breaks (δ = δ_b, from
/// -5/9 F_c for Marshall's rule). Velocity Verlet integrates the force over a step by the
/// trapezoid rule, which is first-order wrong across a jump: it applies dt/2·F(δ^{n+1}) for a
/// contact that existed only for the part (1 - s) of the step, and dt/2·F^n for one that broke
/// after the part s. The event is located by the drift of this step (δ moves linearly with the
/// positions), and the step's impulse is replaced by the one of the part in contact: the
/// elastic part exactly, ∫F dt = ∫F dδ / (dδ/dt) with the closed-form work (`jkr_work_ratio`,
/// so the energy the contact exchanges is the potential's), the dashpot by the trapezoid. The
/// difference J is applied through this evaluation's force, F_n + J/dt, which both half kicks
/// use (this step's second, the next one's first): velocities carry J/2 at the synchronised time
/// and all of it from the next half step on, positions all of it.
///
/// Onset: the contact formed in this step when δ^{n+1} ≤ v_n dt (v_n the approach speed at the
/// half step, with which the positions moved); otherwise (a particle placed in contact)
/// nothing is corrected. Returns the force to use in place of F_n = F_e + F_d at δ^{n+1}.
///
/// The impulse alone leaves the positions behind: the force of the part in contact, τ =
/// (1 - s)·dt, would have moved the pair by -M/m* by t^{n+1}, M = ∫(t^{n+1} - t) F dt ≈
/// τ²(F_0/3 + F_n/6) (F linear from the touch, F_0 = -8/9 F_c plus the dashpot there), while the
/// drift moved it at constant speed. The error is O(τ²), and e = √(1 - (V_s/V)²) magnifies it
/// just above the sticking speed (0.013 at the automatic step before this correction). A
/// displacement dipole delivers it: X = M/dt² in this evaluation and -X in the next one
/// (`pending`, kept in the contact's history) move the pair by -X·dt²/m* over the next step and
/// carry no net impulse. X is rounded to float so that the two halves cancel exactly.
template <class S>
__attribute__((noinline)) Real jkr_onset_force(const ContactGeom& g, const ContactMaterial& mat,
                                               Real F_n, Real F_e, Real a, Real v_n,
                                               [[maybe_unused]] Real v_d, Real dt, float& pending) {
  const Real vdt = v_n * dt;
  if (!(vdt > 0) || !(g.delta <= vdt)) return F_n;
  const Real s = 1.0 - g.delta / vdt;  // part of the step before the touch
  const JkrConstants& k = g.jkr;
  Real J = k.F_c * k.delta_c * jkr_work_ratio(kJkrX0, a / k.a0) / v_n;  // elastic, exact in δ
  Real F_0 = k.F_c * jkr_force_ratio(kJkrX0);                           // -8/9 F_c
  if constexpr (S::kDamp) {
    const Real D0 = tsuji_eta(mat.alpha, g.m, mat.E, kJkrX0 * k.a0) * v_d;
    J += 0.5 * (1.0 - s) * dt * (D0 + (F_n - F_e));
    F_0 += D0;
  }
  const Real tau = (1.0 - s) * dt;
  const float X = static_cast<float>(tau * tau * (F_0 / 3.0 + F_n / 6.0) / (dt * dt));
  pending = -X;
  // VV's share of this step from F_n is dt/2·F_n; the part in contact is J.
  return F_n + (J - 0.5 * dt * F_n) / dt + static_cast<Real>(X);
}

/// Break: the contact (contact radius a_prev at the previous evaluation, δ^n on the branch)
/// reached δ_b after the part s = (δ^n - δ_b)/(δ^n - δ^{n+1}) of the step; the first half kick
/// gave dt/2·F^n, the contact owed ∫_{t_n}^{t_b} F dt. Returns that difference over dt, or 0
/// when the pair did not separate in this step (nothing to locate).
template <class S>
__attribute__((noinline)) Real jkr_break_force(const ContactGeom& g, const ContactMaterial& mat,
                                               Real a_prev, Real dt) {
  const JkrConstants& k = g.jkr;
  if (!(a_prev > 0)) return 0;
  const Real x_n = a_prev / k.a0;
  const Real d_n = jkr_overlap_ratio(x_n) * k.delta_c;
  const Real d_b = std::fmax(mat.break_ratio * k.delta_c, -k.delta_c);
  const Real sep = d_n - g.delta;  // > 0: the overlap fell by this much in the step
  if (!(sep > 0) || !(d_n > d_b)) return 0;
  const Real s = std::fmin(1.0, (d_n - d_b) / sep);
  const Real rate = -sep / dt;  // dδ/dt in this step
  const Real a_b = jkr_contact_radius(d_b, k, a_prev);
  const Real E_n = jkr_force(a_prev, k);
  Real J = k.F_c * k.delta_c * jkr_work_ratio(x_n, a_b / k.a0) / rate;  // elastic, exact in δ
  Real F_n = E_n;
  if constexpr (S::kDamp) {
    const Real v_d = mat.predict ? g.v_damp : dot(g.v_rel, g.n);
    const Real D_n = tsuji_eta(mat.alpha, g.m, mat.E, a_prev) * v_d;
    const Real D_b = tsuji_eta(mat.alpha, g.m, mat.E, a_b) * v_d;
    J += 0.5 * s * dt * (D_n + D_b);
    F_n += D_n;
  }
  return (J - 0.5 * dt * F_n) / dt;
}

/// Evaluate the contact; returns false (and leaves `out` untouched) when there is none. The
/// JKR hysteresis (§4.3): a contact forms at δ ≥ 0 and persists until δ ≤ break_ratio·δ_c.
// Always inlined into the pair and wall sweeps (the event corrections above stay out of line:
// with them inlined GCC stopped inlining this one, +40 % on a clogged channel).
template <class S>
inline __attribute__((always_inline)) bool evaluate_contact(const ContactGeom& g,
                                                            const ContactMaterial& mat,
                                                            ContactHistory& h, Real dt,
                                                            ContactOut& out) {
  Real a, F_ne, F_c = 0;
  [[maybe_unused]] bool onset = false;
  [[maybe_unused]] Real s_jkr = 0;  // (a/a0)^{1/2}
  if constexpr (S::kJkr) {
    if (!h.active) {
      if (g.delta < 0) return false;
      h.active = 1;
      h.a = 0;
      h.pending = 0;
      onset = true;
    } else if (g.delta <= mat.break_ratio * g.jkr.delta_c * (1.0 - 1e-12)) {
      const Real a_prev = h.a, owed = static_cast<Real>(h.pending);
      h = ContactHistory{};
      if (!mat.locate) return false;
      // Broken inside this step: the force it still owes (or the excess the first half kick
      // gave), applied once, and the onset dipole's second half if the contact lasted one
      // step; no contact remains (h is cleared, the tangential springs too).
      const Real C = jkr_break_force<S>(g, mat, a_prev, dt) + owed;
      if (C == 0) return false;
      out = ContactOut{};
      out.F_i = -C * g.n;
      out.F_n = C;
      return true;
    }
    s_jkr = jkr_root_s(g.delta, g.jkr, h.a);
    a = g.jkr.a0 * s_jkr * s_jkr;
    F_c = g.jkr.F_c;
    F_ne = F_c * jkr_force_ratio_s(s_jkr);
  } else {
    if (g.delta <= 0) {
      if (h.active) h = ContactHistory{};
      return false;
    }
    h.active = 1;
    a = hertz_contact_radius(g.delta, g.R);
    F_ne = hertz_force(a, g.R, mat.E);
    if (mat.k_coh > 0) F_ne -= mat.k_coh * sjkr_area(g.delta, g.r_i, g.r_j, g.R);
  }
  h.a = a;
  const Real v_n = dot(g.v_rel, g.n);  // approach positive
  Real eta = 0, F_n = F_ne;
  [[maybe_unused]] const Real v_d = mat.predict ? g.v_damp : v_n;
  if constexpr (S::kDamp) {
    // JKR: √a = √a0·s, the square root off the path through the root (same η as tsuji_eta)
    if constexpr (S::kJkr)
      eta = mat.alpha * std::sqrt(g.m * 4.0 / 3.0 * mat.E * g.jkr.a0) * s_jkr;
    else
      eta = tsuji_eta(mat.alpha, g.m, mat.E, a);
    F_n += eta * v_d;
  }
  if constexpr (S::kJkr) {
    if (onset && mat.locate) {
      F_n = jkr_onset_force<S>(g, mat, F_n, F_ne, a, v_n, v_d, dt, h.pending);
    } else if (h.pending != 0) {  // the onset dipole's second half (one step after the touch)
      F_n += static_cast<Real>(h.pending);
      h.pending = 0;
    }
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
    const Real k_r = 4.0 * F_c * s_jkr * s_jkr * s_jkr;  // 4 F_c (a/a0)^{3/2}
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
