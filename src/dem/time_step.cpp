#include "lbdem/dem/time_step.hpp"

#include <cmath>
#include <limits>

#include "lbdem/dem/contact/kernels/hertz.hpp"
#include "lbdem/dem/contact/kernels/jkr.hpp"
#include "lbdem/dem/contact/kernels/sjkr.hpp"

namespace lbdem::dem {

std::vector<TimeStepCriterion> time_step_criteria(const TimeStepInputs& in) {
  std::vector<TimeStepCriterion> c;
  const Real r = in.r_min;
  const Real m = 4.0 / 3.0 * kPi * r * r * r * in.density;
  // Rayleigh: T_R = π r sqrt(ρ/G) / (0.1631ν + 0.8766), G = E/(2(1+ν)).
  const Real G = in.youngs / (2 * (1 + in.poisson));
  c.push_back(
      {"Rayleigh", kPi * r * std::sqrt(in.density / G) / (0.1631 * in.poisson + 0.8766), 0.2});
  // Hertz collision time at the impact speed: pair (m* = m/2, R* = r/2) and wall (m, r).
  if (in.impact_speed > 0) {
    Real tc = contact::hertz_collision_time(0.5 * m, 0.5 * r, in.E_pair, in.impact_speed);
    if (in.E_wall > 0)
      tc = std::fmin(tc, contact::hertz_collision_time(m, r, in.E_wall, in.impact_speed));
    c.push_back({"Hertz collision", tc, 1.0 / 30.0});
  }
  // JKR oscillation about the zero-load equilibrium: k_eq = (6/5) E* a0, T = 2π sqrt(m*/k_eq).
  auto jkr_period = [](Real R, Real E, Real gamma, Real meff) {
    const auto k = contact::jkr_constants(R, E, gamma);
    return 2 * kPi * std::sqrt(meff / (1.2 * E * k.a0));
  };
  if (in.gamma_pair > 0 || (in.gamma_wall > 0 && in.E_wall > 0)) {
    Real T = std::numeric_limits<Real>::infinity();
    if (in.gamma_pair > 0) T = jkr_period(0.5 * r, in.E_pair, in.gamma_pair, 0.5 * m);
    if (in.gamma_wall > 0 && in.E_wall > 0)
      T = std::fmin(T, jkr_period(r, in.E_wall, in.gamma_wall, m));
    c.push_back({"JKR oscillation", T, 1.0 / 30.0});
  }
  // SJKR: the oscillation in the cohesive well about δ_eq (stiffness πkR*), pair and wall.
  if (in.k_pair > 0 || (in.k_wall > 0 && in.E_wall > 0)) {
    Real T = std::numeric_limits<Real>::infinity();
    if (in.k_pair > 0) T = contact::sjkr_well_period(in.k_pair, 0.5 * r, 0.5 * m);
    if (in.k_wall > 0 && in.E_wall > 0)
      T = std::fmin(T, contact::sjkr_well_period(in.k_wall, r, m));
    c.push_back({"SJKR oscillation", T, 1.0 / 30.0});
  }
  if (in.drag_time > 0) c.push_back({"drag relaxation", in.drag_time, 0.2});
  return c;
}

Real automatic_time_step(const std::vector<TimeStepCriterion>& c, Real safety, std::string* which) {
  Real best = std::numeric_limits<Real>::infinity();
  for (const auto& k : c)
    if (k.bound() < best) {
      best = k.bound();
      if (which) *which = k.name;
    }
  return safety * best;
}

}  // namespace lbdem::dem
