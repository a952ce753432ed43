// Boundary recipes as pure functions (physics.md §2.5); the solver applies them over
// precomputed lists.
#pragma once
#include "lbdem/fluid/equilibrium.hpp"

namespace lbdem::fluid {

/// Linear Bouzidi coefficients for a link of fluid fraction q ∈ (0, 1] (q = ½: halfway
/// bounce-back). The unknown f_ī(x_f, t+1) = ca·A + cb·B with
///   q < ½: A = f_i*(x_f), B = f_i*(x_f − c_i)  (ca = 2q, cb = 1 − 2q)
///   q ≥ ½: A = f_i*(x_f), B = f_ī*(x_f)         (ca = 1/(2q), cb = (2q − 1)/(2q)).
struct BouzidiCoefficients {
  double ca = 1, cb = 0;
  bool uses_upstream = false;  ///< B is the node behind x_f (q < ½)
};
inline BouzidiCoefficients bouzidi(double q) {
  if (q < 0.5) return {2 * q, 1 - 2 * q, true};
  return {1 / (2 * q), (2 * q - 1) / (2 * q), false};
}

/// Non-equilibrium extrapolation [GZS02b] in post-collision form:
/// f*(x_b) = f^eq(ρ_b, u_b) + [f* − f^eq](x_b + n), with f1 the post-collision populations of
/// the inner neighbour and G the body acceleration (Σ c f* = ρu + ρG/2).
/// Velocity inlet (u_b given): ρ_b = ρ(x_b + n). Pressure outlet (ρ_b given): u_b = u(x_b + n).
template <class L>
inline void neq_extrapolation(const double* f1, const double* G, bool velocity_inlet,
                              const double* u_in, double rho_out, double* fb) {
  double rho1, j[3];
  moments<L>(f1, rho1, j[0], j[1], j[2]);
  double u1[3];
  for (int a = 0; a < 3; ++a) u1[a] = j[a] / rho1 - 0.5 * G[a];
  if (L::D == 2) u1[2] = 0;
  double feq1[L::Q], feqb[L::Q];
  equilibrium<L>(rho1, u1, 1.0, feq1);
  if (velocity_inlet)
    equilibrium<L>(rho1, u_in, 1.0, feqb);
  else
    equilibrium<L>(rho_out, u1, 1.0, feqb);
  for (int q = 0; q < L::Q; ++q) fb[q] = feqb[q] + (f1[q] - feq1[q]);
}

}  // namespace lbdem::fluid
