// Two-body DEM validation against closed forms (physics.md §4.3-4.6, §6), driven through the
// decks in inputs/ (the same code path as `lbdem run`).
#include <gtest/gtest.h>

#include <cmath>

#include "dem_deck_runner.hpp"
#include "lbdem/dem/contact/kernels/jkr.hpp"
#include "lbdem/dem/contact/kernels/sjkr.hpp"
#include "lbdem/scene/deck.hpp"

using namespace lbdem;
using lbdem::test::print_validation;
using lbdem::test::run_deck;

TEST(DemValidation, QuasiStaticPulloff) {
  auto r = run_deck("dem_pulloff.toml");
  ASSERT_EQ(r.results.at("broke"), 1.0);
  const double ef = r.results.at("pulloff_force_error");
  const double ed = r.results.at("detachment_overlap_error");
  print_validation("dem_pulloff_force", ef, r.wall_s,
                   fmt::format("max_tensile_N={:.6g} F_c_N={:.6g}",
                               r.results.at("max_tensile_force"), r.results.at("pulloff_force")));
  print_validation(
      "dem_pulloff_detachment", ed, r.wall_s,
      fmt::format("delta_break_m={:.6g} delta_c_m={:.6g}", r.results.at("detachment_overlap"),
                  r.results.at("critical_overlap")));
  EXPECT_LT(ef, 1e-2);
  EXPECT_LT(ed, 1e-2);
}

TEST(DemValidation, PulloffHistorySurvivesRebuilds) {
  // A skin of 1e-13 m forces a neighbour rebuild (re-sort, new pair list) every step; the
  // tensile contact (δ < 0) only exists through its carried-over history.
  auto r = run_deck("dem_pulloff.toml", {"particles.neighbor.skin=1e-13"});
  EXPECT_GT(r.results.at("particles_rebuilds"), 0.5 * r.results.at("particles_steps"));
  const double ed = r.results.at("detachment_overlap_error");
  print_validation("dem_pulloff_rebuild_every_step", ed, r.wall_s);
  EXPECT_LT(ed, 1e-2);
  EXPECT_LT(r.results.at("pulloff_force_error"), 1e-2);
}

TEST(DemValidation, PulloffLammpsBreakRule) {
  // LAMMPS breaks where F = -F_c, at δ = -3^{-2/3} δ_c = -0.4807 δ_c.
  auto r = run_deck("dem_pulloff.toml", {"particles.contact.break_rule=\"lammps\""});
  const double ed = r.results.at("detachment_overlap_error");
  print_validation("dem_pulloff_lammps_rule", ed, r.wall_s);
  EXPECT_LT(ed, 1e-2);
  EXPECT_LT(r.results.at("pulloff_force_error"), 1e-2);
}

// SJKR (particles.contact.normal = "sjkr", LIGGGHTS's simplified JKR) with the k mapped from γ:
// the quasi-static pull of dem_pulloff.toml peaks at JKR's F_c = 3πγR* (computed here from γ)
// to the mapping's exact-area error 3δ_m/(8R*) = 6.5e-4 at φ = 1500 (bound 1e-3), and the contact
// ends at δ = 0 (one step of the pull = 5e-4 δ_m), where JKR holds it to −δ_c.
TEST(DemValidation, SjkrPulloffAtJkrForceAndNoHysteresis) {
  const double R = 2.5e-6, E = 6.5e6, gamma = 8.29e-5, dt = 1e-9;
  const double k = lbdem::dem::contact::sjkr_k_matching_pulloff(R, E, gamma);
  const double dm = std::pow(M_PI * k * std::sqrt(R) / E, 2);  // δ_m, the peak's overlap
  const double d0 = 3 * dm, v = dm / 2000 / dt;                // start past δ_eq = 2.25 δ_m
  auto r = run_deck("dem_pulloff.toml",
                    {"particles.contact.normal=\"sjkr\"",
                     fmt::format("particles.init.positions=[4.5e-5,5e-5,5e-5,{:.17g},5e-5,5e-5]",
                                 4.5e-5 + 1e-5 - d0),
                     fmt::format("particles.init.velocities=[0,0,0,{:.17g},0,0]", v),
                     fmt::format("simulation.end_time={:.17g}", (d0 + 0.5 * dm) / v)});
  ASSERT_EQ(r.results.at("broke"), 1.0);
  const double F_c = 3 * M_PI * gamma * R;
  const double ef = std::fabs(r.results.at("max_tensile_force") - F_c) / F_c;
  const double ed = std::fabs(r.results.at("detachment_overlap")) / dm;
  print_validation("dem_sjkr_pulloff_force", ef, r.wall_s,
                   fmt::format("max_tensile_N={:.6g} F_c_N={:.6g} predicted_rel={:.3g}",
                               r.results.at("max_tensile_force"), F_c, 3 * dm / (8 * R)));
  print_validation("dem_sjkr_detachment_at_zero", ed, r.wall_s);
  EXPECT_LT(ef, 1e-3);
  EXPECT_LT(ed, 1e-3);
}

// An SJKR collision without damping is elastic at any speed: the well gives back what it took.
// At 2 mm/s, below JKR's sticking velocity (3.2 mm/s at φ = 1500), the same pair with full JKR
// sticks (its hysteresis keeps F_c δ_c-scale energy).
TEST(DemValidation, SjkrCollisionIsElasticWhereJkrSticks) {
  const std::vector<std::string> slow = {
      "particles.surface_energy=8.29e-5", "particles.init.velocities=[1e-3,0,0,-1e-3,0,0]",
      "particles.init.positions=[4.45e-5,5e-5,5e-5,5.451e-5,5e-5,5e-5]",
      "simulation.end_time=4e-5"};
  auto with = [&](const char* normal) {
    auto o = slow;
    o.push_back(fmt::format("particles.contact.normal=\"{}\"", normal));
    return run_deck("dem_hertz_collision.toml", o);
  };
  auto s = with("sjkr");
  ASSERT_EQ(s.results.at("stuck"), 0.0);
  const double ee = s.results.at("restitution_error"), eE = s.results.at("energy_error");
  print_validation("dem_sjkr_elastic_restitution", ee, s.wall_s,
                   fmt::format("e={:.6f}", s.results.at("restitution")));
  print_validation("dem_sjkr_elastic_energy", eE, s.wall_s);
  EXPECT_LT(ee, 1e-3);
  EXPECT_LT(eE, 1e-4);
  auto j = with("jkr");
  EXPECT_EQ(j.results.at("stuck"), 1.0);
}

TEST(DemValidation, ZeroLoadEquilibrium) {
  auto r = run_deck("dem_equilibrium.toml");
  const double eo = r.results.at("equilibrium_overlap_error");
  const double ea = r.results.at("equilibrium_radius_error");
  print_validation("dem_equilibrium_overlap", eo, r.wall_s);
  print_validation("dem_equilibrium_radius", ea, r.wall_s);
  EXPECT_LT(eo, 1e-2);
  EXPECT_LT(ea, 1e-2);
}

TEST(DemValidation, ElasticHertzCollision) {
  auto r = run_deck("dem_hertz_collision.toml");
  ASSERT_EQ(r.results.at("stuck"), 0.0);
  const double ee = r.results.at("restitution_error");
  const double et = r.results.at("contact_time_error");
  const double eE = r.results.at("energy_error");
  print_validation("dem_hertz_restitution", ee, r.wall_s);
  print_validation("dem_hertz_contact_time", et, r.wall_s,
                   fmt::format("t_c_s={:.6g} t_analytic_s={:.6g}", r.results.at("contact_time"),
                               r.results.at("contact_time_analytic")));
  print_validation("dem_hertz_energy", eE, r.wall_s);
  EXPECT_LT(ee, 1e-3);
  EXPECT_LT(et, 2e-2);
  EXPECT_LT(eE, 1e-4);
}

TEST(DemValidation, TsujiDampedHertzRestitution) {
  // γ = 0 with the Tsuji dashpot: the measured restitution reproduces the input e (α(e) fit).
  for (double e : {0.3, 0.5, 0.8}) {
    auto r = run_deck("dem_hertz_collision.toml", {fmt::format("particles.restitution={}", e)});
    const double err = std::fabs(r.results.at("restitution") - e) / e;
    print_validation(fmt::format("dem_tsuji_restitution_e{}", e), err, r.wall_s,
                     fmt::format("measured={:.5f}", r.results.at("restitution")));
    EXPECT_LT(err, 3e-2);
  }
}

TEST(DemValidation, TsujiDampedWallRestitution) {
  for (double e : {0.3, 0.5, 0.8}) {
    auto r = run_deck(
        "dem_wall_collision.toml",
        {fmt::format("particles.restitution={}", e), "particles.surface_energy=0.0",
         "particles.contact.normal=\"hertz\"", "particles.walls.adhesion=false",
         "particles.init.velocities=[0.0,-0.1,0.0]", "particles.time_step.impact_speed=0.2",
         "particles.time_step.dt=1e-9", "simulation.end_time=4e-6"});
    const double err = std::fabs(r.results.at("restitution") - e) / e;
    print_validation(fmt::format("dem_tsuji_wall_restitution_e{}", e), err, r.wall_s,
                     fmt::format("measured={:.5f}", r.results.at("restitution")));
    EXPECT_LT(err, 3e-2);
  }
}

namespace {
/// Pair collision at relative impact speed `ratio`·V_s (deck dem_jkr_collision.toml).
lbdem::test::DeckRun jkr_collision(double ratio, double dt = 1e-8) {
  const double Vs = 3.1875640781678753e-3;  // V_s of the deck's pair (checked below)
  const double v = 0.5 * ratio * Vs;
  return run_deck(
      "dem_jkr_collision.toml",
      {fmt::format("particles.init.velocities=[{:.17g},0.0,0.0,{:.17g},0.0,0.0]", v, -v),
       fmt::format("particles.time_step.dt={:.17g}", dt)});
}
}  // namespace

TEST(DemValidation, AdhesiveCollisionStickingVelocity) {
  // Sticking below and rebound above V_s = sqrt(2 ΔE/m*), ΔE = 0.9355 F_c δ_c (physics.md §4.3,
  // our own energy balance; Thornton & Ning [TN98] give the same scaling).
  auto lo = jkr_collision(0.9);
  auto hi = jkr_collision(1.1);
  const double Vs = lo.results.at("sticking_velocity");
  EXPECT_NEAR(Vs, 3.1875640781678753e-3, 1e-6);
  EXPECT_EQ(lo.results.at("stuck"), 1.0);
  EXPECT_EQ(hi.results.at("stuck"), 0.0);
  // Bisection on the simulated threshold, 8 halvings of [0.9, 1.1] V_s: the threshold lies in
  // the final interval, whose midpoint is within half its width, 0.2/2⁹ = 3.9e-4, of it.
  double a = 0.9, b = 1.1;
  double wall = lo.wall_s + hi.wall_s;
  for (int it = 0; it < 8; ++it) {
    const double m = 0.5 * (a + b);
    auto r = jkr_collision(m);
    wall += r.wall_s;
    (r.results.at("stuck") == 1.0 ? a : b) = m;
  }
  const double Vsim = 0.5 * (a + b) * Vs;
  // V_s from the closed form, computed here (not the probe's): physics.md §4.3, F_c = 3πγR*,
  // a₀ = (9πγR*²/E*)^{1/3}, δ_c = a₀²/(2·6^{1/3}R*), V_s = 1.368 √(F_c δ_c/m*), with the deck's
  // d = 10 µm, ρ = 2600, E* = 6.5 MPa, γ = 8.29e-5 J/m² (R* = r/2, m* = m/2).
  const double r = 5e-6, Rs = 0.5 * r, gamma = 8.29e-5, E = 6.5e6;
  const double m_eff = 0.5 * 2600.0 * 4.0 / 3.0 * M_PI * r * r * r;
  const double Fc = 3 * M_PI * gamma * Rs, a0 = std::cbrt(9 * M_PI * gamma * Rs * Rs / E);
  const double dc = a0 * a0 / (2 * std::cbrt(6.0) * Rs);
  const double Vs_closed = 1.368 * std::sqrt(Fc * dc / m_eff);
  const double err = std::fabs(Vsim / Vs_closed - 1);
  print_validation("dem_jkr_sticking_velocity", err, wall,
                   fmt::format("V_sim={:.6g} V_s={:.6g} V_s_probe={:.6g}", Vsim, Vs_closed, Vs));
  // Bound: the bisection's resolution, its full width 0.2/2⁸ = 7.8e-4 (the midpoint is within
  // half of it, plus 1.1e-4 for the rounding of 1.368 = √(2·0.9355) ≈ 1.36785): 8e-4. It was
  // 0.1, which the bracketing at 0.9 and 1.1 V_s above already guaranteed.
  EXPECT_LT(err, 8e-4);
}

TEST(DemValidation, AdhesiveRestitutionCurve) {
  // e(V) against sqrt(1 - (V_s/V)²) at dt ≈ t_c/400.
  for (double ratio : {1.2, 1.5, 2.0, 4.0}) {
    auto r = jkr_collision(ratio);
    const double e = r.results.at("restitution"), ex = r.results.at("restitution_expected");
    const double err = std::fabs(e - ex) / ex;
    print_validation(fmt::format("dem_jkr_restitution_V{}Vs", ratio), err, r.wall_s,
                     fmt::format("e={:.5f} e_analytic={:.5f}", e, ex));
    EXPECT_LT(err, 2e-2);
  }
}

TEST(DemValidation, JkrWallCollision) {
  auto r = run_deck("dem_wall_collision.toml");
  const double e = r.results.at("restitution"), ex = r.results.at("restitution_expected");
  const double err = std::fabs(e - ex) / ex;
  print_validation("dem_wall_restitution_1.5Vs", err, r.wall_s,
                   fmt::format("e={:.5f} e_analytic={:.5f} V_s={:.6g}", e, ex,
                               r.results.at("sticking_velocity")));
  EXPECT_LT(err, 2e-2);
  // Below the wall's V_s the particle sticks to the wall.
  auto s = run_deck("dem_wall_collision.toml", {"particles.init.velocities=[0.0,-2.5e-3,0.0]"});
  EXPECT_EQ(s.results.at("stuck"), 1.0);
  print_validation("dem_wall_sticks_below_Vs", s.results.at("stuck") == 1.0 ? 0.0 : 1.0, s.wall_s);
}

TEST(DemValidation, FreezeWall) {
  auto r = run_deck("dem_freeze_wall.toml");
  EXPECT_EQ(r.results.at("frozen_count"), 1.0);
  const double d = r.results.at("frozen_max_displacement");
  print_validation("dem_freeze_wall", d, r.wall_s,
                   fmt::format("frozen={} particle1_speed={:.4g}", r.results.at("frozen_count"),
                               r.results.at("particle1_speed")));
  EXPECT_EQ(d, 0.0);
  // The follower was hit into the frozen one and no longer moves down at 1.5 cm/s.
  EXPECT_LT(r.results.at("particle1_speed"), 1.5e-2);
}

TEST(DemValidation, SlidingCoulombLimit) {
  auto r = run_deck("dem_sliding.toml");
  const double err = r.results.at("sliding_force_error");
  print_validation("dem_sliding_hertz", err, r.wall_s,
                   fmt::format("F_t={:.6g} mu_Fn={:.6g}", r.results.at("max_tangential_force"),
                               r.results.at("coulomb_limit")));
  EXPECT_LT(err, 1e-2);
  // Adhesive wall: the limit is μ|F_ne + 2F_c|; with tiny skin (history carried by permutation).
  auto j = run_deck("dem_sliding.toml",
                    {"particles.surface_energy=8.29e-5", "particles.contact.normal=\"jkr\"",
                     "particles.walls.adhesion=true", "particles.neighbor.skin=1e-13"});
  const double ej = j.results.at("sliding_force_error");
  print_validation("dem_sliding_jkr", ej, j.wall_s,
                   fmt::format("F_t={:.6g} limit={:.6g}", j.results.at("max_tangential_force"),
                               j.results.at("coulomb_limit")));
  EXPECT_LT(ej, 1e-2);
}

namespace {
/// A constant external force along x on every particle, with a drag-like relaxation time.
class ConstantForce : public dem::ExternalForce {
 public:
  ConstantForce(double f, double tau) : f_(f), tau_(tau) {}
  void add(const dem::ParticleStore& p, double, dem::ForceArrays out) override {
    for (std::size_t i = 0; i < p.size(); ++i) out.fx[i] += f_;
  }
  double relaxation_time() const override { return tau_; }

 private:
  double f_, tau_;
};
}  // namespace

TEST(DemValidation, ExternalForceHookAndDragStep) {
  // Verlet is exact for a constant force: x(t) = x0 + F t²/(2m) to round-off.
  const auto deck =
      scene::Deck::from_file(test::input_path("dem_wall_collision.toml"), scene::full_schema(),
                             {"particles.init.velocities=[0.0,0.0,0.0]"});
  auto mod = dem::make_module(deck, scene::geometry_from_deck(deck));
  auto& pm = dynamic_cast<dem::ParticleModule&>(*mod);
  const double F = 1e-12;
  pm.set_external_force(std::make_shared<ConstantForce>(F, 1e-6));
  EXPECT_EQ(mod->dt(), 1e-8);  // the deck's dt is kept (it is below the drag bound 2e-7 s)
  const auto t0 = std::chrono::steady_clock::now();
  mod->initialize();
  const auto& p = pm.solver().particles();
  const double x0 = p.x[0], m = p.m[0];
  const int n = 1000;
  for (int k = 0; k < n; ++k) mod->step();
  const double t = n * mod->dt();
  const double expect = 0.5 * F / m * t * t;
  const double err = std::fabs((p.x[0] - x0) - expect) / expect;
  print_validation("dem_external_force_hook", err,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  EXPECT_LT(err, 1e-9);
  // Without a deck dt, the drag criterion τ/5 lowers the automatic step.
  const auto d2 =
      scene::Deck::from_file(test::input_path("dem_box_agglomeration.toml"), scene::full_schema());
  auto m2 = dem::make_module(d2, scene::geometry_from_deck(d2));
  auto& pm2 = dynamic_cast<dem::ParticleModule&>(*m2);
  const double before = m2->dt();
  pm2.set_external_force(std::make_shared<ConstantForce>(0.0, 5e-8));
  EXPECT_NEAR(m2->dt(), 1e-8, 1e-20);
  EXPECT_LT(m2->dt(), before);
}
