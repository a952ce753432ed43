// Exact half kick with a linear drag (physics.md §4.2, §5.1): over h = Δt/2 with the other force
// F, the drag coefficient K and the fluid velocity u held constant,
//   m dv/dt = F + K (u − v)   ⇒   v(h) = v + φ(a) (h/m) (F + K (u − v)),   a = K h / m,
//   φ(a) = (1 − e^{−a}) / a = −expm1(−a)/a,   φ(0) = 1,
// which is v_∞ + (v − v_∞) e^{−a} with v_∞ = u + F/K, written so that K = 0 is the plain kick
// v + (h/m) F and stays exact (no cancellation) for any a ≥ 0: unconditionally stable, no
// overshoot (e^{−a} > 0), terminal velocity exact.
#pragma once
#include <cmath>
#include <limits>

#include "lbdem/core/real.hpp"

namespace lbdem::dem {

/// φ(a) = (1 − e^{−a})/a, φ(0) = 1 (relative error ≈ 2 ulp for every a: expm1 and one division).
inline Real drag_phi(Real a) {
  return a != 0 ? -std::expm1(-a) / a : Real(1);
}

/// One component of the exact half kick. hm = h/m (s/kg), c = φ(K hm)·hm (from drag_kick_factor).
/// K = 0 gives exactly v + hm·F (the drag term is not even formed: no 0·∞, no signed-zero change).
inline Real drag_kick(Real v, Real F, Real K, Real u, Real c) {
  return v + c * (K != 0 ? F + K * (u - v) : F);
}

/// c = φ(a)·(h/m) with a = K·(h/m): the factor the kick multiplies the total force by.
inline Real drag_kick_factor(Real K, Real hm) {
  return drag_phi(K * hm) * hm;
}

/// ψ(a) = (a − 1 + e^{−a})/a², ψ(0) = 1/2: the position factor of the exact free flight. Series
/// below a = 1/2 (the closed form cancels there: a − 1 + e^{−a} ≈ a²/2), closed form above; both
/// to a few ulp.
inline Real drag_psi(Real a) {
  if (a > 0.5) return (a + std::expm1(-a)) / (a * a);
  // Σ_k c_k (−a)^k with c_k = 1/(k+2)!, k = 0…15 (Horner from k = 15; the first omitted term is
  // below 2^-53 relative for a ≤ 1/2)
  Real c = 1;
  for (int k = 2; k <= 17; ++k) c /= k;  // c_15 = 1/17!
  Real s = c;
  for (int k = 14; k >= 0; --k) {
    c *= Real(k + 3);  // c_k = c_{k+1}·(k + 3)
    s = c - a * s;
  }
  return s;
}

/// Free flight over T (docs/dem.md, "Multi-rate sub-steps"): with F, K, u held constant the exact
/// solution of m dv/dt = F + K (u − v) moves by
///   x(T) − x(0) = v T + e·(F + K (u − v)),   e = ψ(K T/m) T²/m,
/// and its velocity is drag_kick(v, F, K, u, drag_kick_factor(K, T/m)). K = 0 gives the exact
/// constant-force flight v T + F T²/(2m).
inline Real drag_drift_factor(Real K, Real T, Real inv_m) {
  return drag_psi(K * T * inv_m) * T * T * inv_m;
}

/// The last factors asked for, kept (one per thread): in a scene whose particles share K and m
/// (monodisperse, a drag that does not depend on the slip) a loop computes each factor once
/// instead of an expm1 (and for ψ a 16-term series) per particle. Same inputs, same bits.
struct DragFactorMemo {
  static constexpr Real kNone = std::numeric_limits<Real>::quiet_NaN();
  Real kick_K = kNone, kick_hm = kNone, kick_c = 0;
  Real drift_K = kNone, drift_T = kNone, drift_im = kNone, drift_e = 0;
  /// drag_kick_factor(K, hm)
  Real kick(Real K, Real hm) {
    if (!(K == kick_K && hm == kick_hm)) kick_K = K, kick_hm = hm, kick_c = drag_kick_factor(K, hm);
    return kick_c;
  }
  /// drag_drift_factor(K, T, inv_m)
  Real drift(Real K, Real T, Real inv_m) {
    if (!(K == drift_K && T == drift_T && inv_m == drift_im))
      drift_K = K, drift_T = T, drift_im = inv_m, drift_e = drag_drift_factor(K, T, inv_m);
    return drift_e;
  }
};

/// Drag impulse received during that half kick (N s): what the exact ODE gives, m(v' − v) − F h,
/// taken from the velocities actually stored so that the particle's momentum history and the
/// impulse handed to the fluid agree to rounding.
inline Real drag_kick_impulse(Real m, Real v0, Real v1, Real F, Real h) {
  return m * (v1 - v0) - F * h;
}

}  // namespace lbdem::dem
