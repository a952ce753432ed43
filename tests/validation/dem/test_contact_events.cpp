// Issue 8's accuracy guard for the automatic step: head-on JKR impacts (pair and wall) at the
// automatic DEM step against the same impact at a 100× smaller step, over impact speeds
// 1e-5–1 m/s, φ = 15 and 15000 and both moduli (6.5 MPa and 1 GPa); undamped, both also against
// the energy balance e = √(1 − (V_s/V)²) (stick at or below V_s). Contact onset and break
// are located inside the step (docs/dem.md, "Contact events"); tools/jkr_impacts.py runs the
// wider sweep (φ = 15, 150, 1500, 15000, half decades) into docs/jkr_impacts.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dem_deck_runner.hpp"

using lbdem::test::DeckRun;
using lbdem::test::print_validation;
using lbdem::test::run_deck;

namespace {

constexpr double kRhoP = 2600.0, kD = 10e-6, kU = 0.0058333;
/// |e − e_analytic| allowed at dt/100 (undamped): measured ≤ 2.8e-6 over the 8 families' speeds
/// above V_s (wall, 1 GPa, φ = 15000 the worst), so 1e-5.
constexpr double kRefAnalytic = 1e-5;

struct Impact {
  bool wall;
  double E, phi, e_in, V;
};

std::vector<std::string> material(const Impact& c) {
  const double gamma = c.phi * kRhoP * kU * kU * 0.25 * kD;  // φ with R* = r/2 (physics.md §1.6)
  return {fmt::format("particles.effective_modulus={:.17g}", c.E),
          fmt::format("particles.surface_energy={:.17g}", gamma),
          fmt::format("particles.restitution={:.17g}", c.e_in)};
}

std::vector<std::string> placement(const Impact& c, double gap) {
  const double r = 0.5 * kD;
  if (c.wall)
    return {fmt::format("particles.init.positions=[5e-5,{:.17g},5e-5]", r + gap),
            fmt::format("particles.init.velocities=[0,{:.17g},0]", -c.V)};
  return {
      fmt::format("particles.init.positions=[{:.17g},5e-5,5e-5,{:.17g},5e-5,5e-5]",
                  5e-5 - r - 0.5 * gap, 5e-5 + r + 0.5 * gap),
      fmt::format("particles.init.velocities=[{:.17g},0,0,{:.17g},0,0]", 0.5 * c.V, -0.5 * c.V)};
}

const char* deck_of(const Impact& c) {
  return c.wall ? "dem_jkr_wall_impact.toml" : "dem_jkr_impact.toml";
}

/// The automatic step of this impact (the deck sets none; it depends on E*, γ and the speed).
double automatic_step(const Impact& c) {
  auto o = material(c);
  for (auto& s : placement(c, 1e-9)) o.push_back(s);
  return run_deck(deck_of(c), o, 0).module->dt();
}

struct Outcome {
  double e = 0, stuck = 0, Vs = 0, steps = 0, wall_s = 0;
};

/// The impact at step dt (0: automatic); the gap is `phase`·V·dt_auto, so that the contact
/// begins inside a step at that fraction of it (0.37: a fraction that is not special).
Outcome impact(const Impact& c, double dt_auto, double dt, const std::string& extra = {},
               double phase = 0.37) {
  const double gap = phase * c.V * dt_auto;
  // Long enough to see a stick, short enough that a rebound never reaches the box walls.
  const double end = gap / c.V + 400 * dt_auto + std::min(800 * dt_auto, 1e-5 / c.V);
  auto o = material(c);
  for (auto& s : placement(c, gap)) o.push_back(s);
  o.push_back(fmt::format("simulation.end_time={:.17g}", end));
  if (dt > 0) o.push_back(fmt::format("particles.time_step.dt={:.17g}", dt));
  if (!extra.empty()) o.push_back(extra);
  auto r = run_deck(deck_of(c), o);
  return {r.results.at("restitution"), r.results.at("stuck"), r.results.at("sticking_velocity"),
          r.results.at("steps_per_contact"), r.wall_s};
}

constexpr double kPhases[] = {0.05, 0.37, 0.7, 0.95};

struct Family {
  double worst = 0, worst_near = 0, wall_s = 0;
  int cases = 0, mismatches = 0;
  std::string log;  ///< the cases whose outcome differs from dt/100's
  // Undamped only: against the energy balance e = √(1 − (V_s/V)²) (stuck below V_s), V_s the
  // closed form of the impact's constants (the probe's sticking_velocity, not simulated).
  double analytic = 0;      ///< max |e − e_analytic| at the automatic step
  double analytic_ref = 0;  ///< the same at dt/100
  int analytic_mismatches = 0;
};

/// e of the energy balance (undamped JKR): 0 (stuck) at or below V_s.
double restitution_analytic(double V, double Vs) {
  return V > Vs ? std::sqrt(1 - (Vs / V) * (Vs / V)) : 0.0;
}

/// Every speed of the family: the decades 1e-5 … 1 m/s, and for the undamped law also
/// 1.02, 1.05, 1.2 and 2 V_s. `near` collects |Δe| below 1.2 V_s apart. The automatic step
/// runs each speed with the touch at four fractions of a step (`kPhases`): the error of an
/// impact depends on where in its step the contact begins (0.0138 at 0.05, 0.0060 at 0.37,
/// 1.02 V_s, before the onset dipole); the reference at dt/100 is converged at any of them.
Family sweep(bool wall, double E, double phi, double e_in, const std::string& extra = {}) {
  Family f;
  std::vector<double> speeds{1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0};
  if (e_in == 1.0) {
    const Impact probe{wall, E, phi, e_in, 1.0};
    const double Vs = impact(probe, automatic_step(probe), 0, extra).Vs;
    for (double k : {1.02, 1.05, 1.2, 2.0}) speeds.push_back(k * Vs);
  }
  for (double V : speeds) {
    const Impact c{wall, E, phi, e_in, V};
    const double dt0 = automatic_step(c);
    const Outcome b = impact(c, dt0, dt0 / 100, extra);
    f.wall_s += b.wall_s;
    const bool undamped = e_in == 1.0 && extra.empty();
    const double e_an = restitution_analytic(V, b.Vs);
    if (undamped) {
      if (b.stuck != (V <= b.Vs ? 1.0 : 0.0)) {
        ++f.analytic_mismatches;
        f.log += fmt::format("V={} V_s={}: stuck {} at dt/100, energy balance {}\n", V, b.Vs,
                             b.stuck, V <= b.Vs);
      } else if (!b.stuck) {
        f.analytic_ref = std::max(f.analytic_ref, std::fabs(b.e - e_an));
      }
    }
    for (double phase : kPhases) {
      const Outcome a = impact(c, dt0, 0, extra, phase);
      ++f.cases;
      f.wall_s += a.wall_s;
      if (a.stuck != b.stuck) {
        ++f.mismatches;
        f.log += fmt::format(
            "{} E*={} phi={} e={} V={} phase={}: stuck {} at the automatic step, "
            "{} at dt/100\n",
            wall ? "wall" : "pair", E, phi, e_in, V, phase, a.stuck, b.stuck);
        continue;
      }
      if (undamped && a.stuck == b.stuck && !a.stuck)
        f.analytic = std::max(f.analytic, std::fabs(a.e - e_an));
      const double de = std::fabs(a.e - b.e);
      const bool near = V > a.Vs && V < 1.2 * a.Vs * (1 - 1e-9);
      double& worst = near ? f.worst_near : f.worst;
      worst = std::max(worst, de);
    }
  }
  return f;
}

std::string name_of(bool wall, double E, double phi) {
  return fmt::format("dem_jkr_impacts_{}_E{:.2g}_phi{:.0f}", wall ? "wall" : "pair", E, phi);
}

}  // namespace

TEST(ContactEvents, UndampedImpactsMatchTheSmallStep) {
  // No damping: the only loss is the adhesive hysteresis, and the converged restitution is the
  // energy balance's. Tolerance 0.005 (issue 8) at every speed and touch phase. Just above the
  // threshold (1.02–1.05 V_s) e = sqrt(1 - (V_s/V)²), whose slope 1/(2e)·d(ΔE/E_kin) magnifies
  // the step's residual (≈ 50 steps per contact at 6.5 MPa): measured 0.0041 there with the
  // onset dipole, 0.0138 without it, 0.058 before the events were located (docs/dem.md).
  for (bool wall : {false, true})
    for (double E : {6.5e6, 1e9})
      for (double phi : {15.0, 15000.0}) {
        const Family f = sweep(wall, E, phi, 1.0);
        print_validation(
            name_of(wall, E, phi), f.worst, f.wall_s,
            fmt::format("near_threshold={:.4g} cases={} outcome_mismatches={} "
                        "vs_analytic={:.4g} ref_vs_analytic={:.4g}",
                        f.worst_near, f.cases, f.mismatches, f.analytic, f.analytic_ref));
        EXPECT_EQ(f.mismatches, 0) << f.log;
        EXPECT_LT(f.worst, 0.005) << name_of(wall, E, phi);
        EXPECT_LT(f.worst_near, 0.005) << name_of(wall, E, phi);
        // Not only the same code at dt/100: the energy balance itself. Every outcome (stick
        // below V_s, rebound above) as it predicts; e at the automatic step within the same
        // 0.005 of it; at dt/100 within kRefAnalytic.
        EXPECT_EQ(f.analytic_mismatches, 0) << f.log;
        EXPECT_LT(f.analytic, 0.005) << name_of(wall, E, phi) << " against the energy balance";
        EXPECT_LT(f.analytic_ref, kRefAnalytic) << name_of(wall, E, phi) << " at dt/100";
      }
}

TEST(ContactEvents, HalfStepDashpotConvergesAtFirstOrder) {
  // The control of the damped guard: the dashpot on the half-step velocity is first order, its
  // error halves with the step (docs/dem.md: 0.020, 0.0096, 0.0046 at dt, dt/2, dt/4 for this
  // impact), the predicted one falls by ≥ 3 per halving.
  const Impact c{false, 6.5e6, 15.0, 0.5, 1e-3};
  const double dt0 = automatic_step(c);
  const Outcome ref = impact(c, dt0, dt0 / 100);
  double err[2][3], wall = ref.wall_s;
  for (int p = 0; p < 2; ++p)
    for (int k = 0; k < 3; ++k) {
      const std::string dv = p ? "particles.contact.damping_velocity=half_step" : "";
      const Outcome r = impact(c, dt0, k == 0 ? 0 : dt0 / (1 << k), dv);
      const Outcome f = p ? impact(c, dt0, dt0 / 100, dv) : ref;
      err[p][k] = std::fabs(r.e - f.e);
      wall += r.wall_s + (p ? f.wall_s : 0.0);
    }
  print_validation("dem_jkr_damped_half_step_dashpot", err[1][0], wall,
                   fmt::format("predicted={:.3g},{:.3g},{:.3g} half_step={:.3g},{:.3g},{:.3g}",
                               err[0][0], err[0][1], err[0][2], err[1][0], err[1][1], err[1][2]));
  EXPECT_GT(err[1][0], 0.01);
  EXPECT_GT(err[1][1] / err[1][2], 1.6);  // first order: ≈ 2 per halving
  EXPECT_LT(err[1][1] / err[1][2], 2.6);
  EXPECT_GT(err[0][0] / err[0][1], 3.0);  // predicted: second order
  EXPECT_LT(err[0][0], 0.005);
}

TEST(ContactEvents, WithoutEventLocationTheGuardFails) {
  // The same family with the plain velocity-Verlet evaluation (particles.contact.
  // locate_events = false, as LAMMPS): the first-order error of the force jumps, 0.11 near
  // the threshold and 0.05 above it over the four touch phases (issue 8: "off by up to ≈
  // 0.07"), and one impact at 1.02 V_s sticks that rebounds at dt/100.
  const Family f = sweep(false, 6.5e6, 15000.0, 1.0, "particles.contact.locate_events=false");
  print_validation("dem_jkr_impacts_pair_plain_verlet", std::max(f.worst, f.worst_near), f.wall_s,
                   fmt::format("near_threshold={:.4g} above={:.4g} outcome_mismatches={}",
                               f.worst_near, f.worst, f.mismatches));
  EXPECT_GT(f.worst_near, 0.02);
  EXPECT_GT(f.worst, 0.005);
}

TEST(ContactEvents, DampedImpactsMatchTheSmallStep) {
  // Tsuji dashpot (e = 0.5, the paper decks' value): stick or rebound as at dt/100 for every
  // speed, restitution within 0.005 (issue 8). The dashpot uses the predicted velocity at the
  // force's time (particles.contact.damping_velocity = "predicted", docs/dem.md); on the
  // half-step velocity (as LAMMPS) it converged at first order, 0.030 off near the damped
  // sticking speed (V ≈ 4.6 V_s at 6.5 MPa, e ≈ 0.08). Measured now: 0.0042 there.
  for (bool wall : {false, true})
    for (double E : {6.5e6, 1e9})
      for (double phi : {15.0, 15000.0}) {
        const Family f = sweep(wall, E, phi, 0.5);
        print_validation(name_of(wall, E, phi) + "_damped", std::max(f.worst, f.worst_near),
                         f.wall_s, fmt::format("cases={}", f.cases));
        EXPECT_EQ(f.mismatches, 0) << f.log;
        EXPECT_LT(std::max(f.worst, f.worst_near), 0.005) << name_of(wall, E, phi);
      }
}
