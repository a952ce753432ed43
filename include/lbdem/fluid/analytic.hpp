// Analytic reference solutions used by results() and the validation tests (physics.md §6).
// All in lattice units (lengths in Δx, G an acceleration, ν the lattice viscosity).
#pragma once
#include <cmath>

#include "lbdem/core/real.hpp"

namespace lbdem::fluid::analytic {

/// Plane Poiseuille between walls at y = 0 and y = H: u = G/(2ν) y (H − y).
inline double poiseuille(double y, double H, double G, double nu) {
  return G / (2 * nu) * y * (H - y);
}
/// Mean of the plane Poiseuille profile: G H²/(12ν).
inline double poiseuille_mean(double H, double G, double nu) {
  return G * H * H / (12 * nu);
}

/// Hagen–Poiseuille: u = G/(4ν)(R² − r²); mean G R²/(8ν).
inline double hagen_poiseuille(double r, double R, double G, double nu) {
  return r < R ? G / (4 * nu) * (R * R - r * r) : 0.0;
}
inline double hagen_poiseuille_mean(double R, double G, double nu) {
  return G * R * R / (8 * nu);
}

/// Rectangular duct |y'| ≤ a, |z'| ≤ b (centred coordinates), series solution (White 3-48).
inline double duct(double yc, double zc, double a, double b, double G, double nu, int terms = 41) {
  double s = 0;
  for (int n = 1; n <= 2 * terms - 1; n += 2) {
    const double k = n * kPi / (2 * a);
    const double sign = ((n - 1) / 2) % 2 == 0 ? 1.0 : -1.0;
    // cosh ratio written with exponentials that cannot overflow
    const double ratio = std::exp(k * (std::abs(zc) - b)) * (1 + std::exp(-2 * k * std::abs(zc))) /
                         (1 + std::exp(-2 * k * b));
    s += sign / (double(n) * n * n) * (1 - ratio) * std::cos(k * yc);
  }
  return 16 * a * a * G / (nu * kPi * kPi * kPi) * s;
}
inline double duct_mean(double a, double b, double G, double nu, int terms = 41) {
  double s = 0;
  for (int n = 1; n <= 2 * terms - 1; n += 2)
    s += std::tanh(n * kPi * b / (2 * a)) / std::pow(n, 5);
  return a * a * G / (3 * nu) * (1 - 192 * a / (std::pow(kPi, 5) * b) * s);
}

/// Brinkman channel (Guo–Zhao, ν_e = ν, linear Darcy term εν/K u, body force εG):
/// u = (G K/ν)[1 − cosh(r(y − H/2))/cosh(rH/2)], r = sqrt(ε/K) (physics.md §6).
inline double brinkman(double y, double H, double G, double nu, double eps, double K) {
  const double r = std::sqrt(eps / K);
  const double t = y - H / 2;
  const double ratio = std::exp(r * (std::abs(t) - H / 2)) * (1 + std::exp(-2 * r * std::abs(t))) /
                       (1 + std::exp(-r * H));
  return G * K / nu * (1 - ratio);
}

/// Taylor–Green vortex, k = 2π/L: u = −U cos kx sin ky e^{−2νk²t}, v = U sin kx cos ky e^{…}.
inline void taylor_green(double x, double y, double t, double U, double k, double nu, double& u,
                         double& v) {
  const double d = std::exp(-2 * nu * k * k * t);
  u = -U * std::cos(k * x) * std::sin(k * y) * d;
  v = U * std::sin(k * x) * std::cos(k * y) * d;
}
/// Taylor–Green pressure p = −(ρ U²/4)(cos 2kx + cos 2ky) e^{−4νk²t}.
inline double taylor_green_pressure(double x, double y, double t, double U, double k, double nu) {
  return -0.25 * U * U * (std::cos(2 * k * x) + std::cos(2 * k * y)) *
         std::exp(-4 * nu * k * k * t);
}

/// Bouzidi q for a pipe along x (physics.md §2.5): the fluid fraction of the link from
/// (η, ζ) (relative to the axis, inside) along (cy, cz); lengths in Δx. Returns 0 for
/// axial links (never cut).
inline double pipe_link_q(double eta, double zeta, int cy, int cz, double R) {
  const double a = double(cy * cy + cz * cz);
  if (a == 0) return 0;
  const double b = 2 * (eta * cy + zeta * cz);
  const double c = eta * eta + zeta * zeta - R * R;
  return (-b + std::sqrt(b * b - 4 * a * c)) / (2 * a);
}

}  // namespace lbdem::fluid::analytic
