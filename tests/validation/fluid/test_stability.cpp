// Stability at the edge (issue item 8): refusals and warnings with what to change, and the
// watchdog naming step, node and value when a run is driven unstable.
#include <gtest/gtest.h>

#include <chrono>

#include "fluid_case.hpp"

namespace lbdem::fluid::testing {
namespace {

Report fluid_check(const scene::Deck& d) {
  const scene::Geometry g = scene::geometry_from_deck(d);
  auto m = fluid::make_module(d, g);
  Report r;
  m->report(r);
  return r;
}

const Diagnostic* find(const Report& r, Diagnostic::Level level, const std::string& key) {
  for (const auto& d : r.diagnostics)
    if (d.level == level && d.key == key) return &d;
  return nullptr;
}

double derived(const Report& r, const std::string& name) {
  for (const auto& d : r.derived)
    if (d.name == name) return d.value;
  return std::nan("");
}

TEST(FluidValidation, MachAboveLimitRefused) {
  // Ū such that u_max = 1.5 Ū gives lattice Mach 0.4 at 20 nodes across, τ = 0.8
  const double dx = 0.25e-3 / 20, dt = 0.3 * dx * dx / 3e-6;
  const double u_mean = 0.4 / std::sqrt(3.0) / 1.5 * dx / dt;
  const auto t0 = std::chrono::steady_clock::now();
  const auto d = load("channel_inlet_2d.toml", {fmt::format("fluid.inlet.velocity={}", u_mean)});
  const Report r = fluid_check(d);
  EXPECT_NEAR(derived(r, "lattice Mach"), 0.4, 1e-9);
  ASSERT_TRUE(r.refused());
  const Diagnostic* m = find(r, Diagnostic::Level::kRefuse, "fluid.inlet.velocity");
  ASSERT_NE(m, nullptr);
  EXPECT_NE(m->message.find("Mach"), std::string::npos);
  EXPECT_NE(m->message.find("fluid.tau"), std::string::npos);  // says what to change
  print_validation("mach0.4_refused", r.refused() ? 0.0 : 1.0,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                   fmt::format("message=\"{}\"", m->message.substr(0, 60)));
  // Mach 0.2: warned, not refused
  const Report w = fluid_check(
      load("channel_inlet_2d.toml", {fmt::format("fluid.inlet.velocity={}", u_mean / 2)}));
  EXPECT_FALSE(w.refused());
  EXPECT_NE(find(w, Diagnostic::Level::kWarning, "fluid.inlet.velocity"), nullptr);
}

TEST(FluidValidation, TauLimits) {
  const auto t0 = std::chrono::steady_clock::now();
  const Report r = fluid_check(load("poiseuille_2d.toml", {"fluid.tau=0.5"}));
  ASSERT_TRUE(r.refused());
  EXPECT_NE(find(r, Diagnostic::Level::kRefuse, "fluid.tau"), nullptr);
  const Report b =
      fluid_check(load("poiseuille_2d.toml", {"fluid.tau=0.505", "fluid.collision=\"bgk\""}));
  EXPECT_FALSE(b.refused());
  const Diagnostic* w = find(b, Diagnostic::Level::kWarning, "fluid.collision");
  ASSERT_NE(w, nullptr);
  EXPECT_NE(w->message.find("trt"), std::string::npos);
  const Report t = fluid_check(load("poiseuille_2d.toml", {"fluid.tau=0.505"}));  // TRT: fine
  EXPECT_EQ(find(t, Diagnostic::Level::kWarning, "fluid.collision"), nullptr);
  // error: 1 when a limit was not enforced as asserted above
  print_validation("tau0.5_refused_bgk0.505_warned", ::testing::Test::HasFailure() ? 1.0 : 0.0,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

TEST(FluidValidation, LargestTauForTheDensityVariationIsTheWarningsEdge) {
  // check's τ bound: from a deck at τ = 0.8 it predicts the τ at which the density variation
  // carrying Δp reaches 1 % (δρ ∝ (τ − ½)²). At that τ the check's own δρ must be 1 % (to
  // round-off: the scaling is exact for the analytic Δp), the warning off just below and on
  // just above.
  const auto t0 = std::chrono::steady_clock::now();
  const Report r = fluid_check(load("pipe_inlet_3d.toml", {"fluid.tau=0.8"}));
  const double tau_max = derived(r, "largest tau for δρ/ρ ≤ 1 %");
  ASSERT_TRUE(std::isfinite(tau_max));
  ASSERT_GT(tau_max, 0.8);  // this deck carries δρ = 0.55 % at τ = 0.8
  const Report at =
      fluid_check(load("pipe_inlet_3d.toml", {fmt::format("fluid.tau={:.17g}", tau_max)}));
  const double err = std::abs(derived(at, "density variation") - 0.01) / 0.01;
  EXPECT_LT(err, 1e-9);
  EXPECT_NEAR(derived(at, "largest tau for δρ/ρ ≤ 1 %"), tau_max, 1e-9);
  const auto warned = [](const Report& w) {
    return find(w, Diagnostic::Level::kWarning, "fluid.tau") != nullptr;
  };
  EXPECT_FALSE(warned(
      fluid_check(load("pipe_inlet_3d.toml", {fmt::format("fluid.tau={:.6f}", tau_max - 1e-3)}))));
  EXPECT_TRUE(warned(
      fluid_check(load("pipe_inlet_3d.toml", {fmt::format("fluid.tau={:.6f}", tau_max + 1e-3)}))));
  print_validation("largest_tau_density_variation", err,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                   fmt::format("tau_max={:.6f}", tau_max));
}

TEST(FluidValidation, WatchdogTripsOnRunaway) {
  // a fully periodic box with a body force and no wall: the flow accelerates without bound
  // until the watchdog stops it (lattice Mach > fluid.watchdog_mach)
  const auto d = scene::Deck::from_string(R"(
[simulation]
dimension = 2
steps = 100000
watchdog_every = 50
[geometry]
shape = "box"
length = 1.0e-3
height = 1.0e-3
periodic = ["x", "y"]
cells_across = 16
[fluid]
tau = 0.6
body_force = [1.0e6, 0.0]
)",
                                          scene::full_schema());
  std::string what;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    run(d, {.watchdog_every = 50});
  } catch (const WatchdogError& e) {
    what = e.what();
  }
  print_validation("watchdog_runaway", what.empty() ? 1.0 : 0.0,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                   fmt::format("message=\"{}\"", what.substr(0, 80)));
  ASSERT_FALSE(what.empty()) << "the watchdog did not trip";
  EXPECT_NE(what.find("step"), std::string::npos);
  EXPECT_NE(what.find("(i, j, k)"), std::string::npos);
  EXPECT_NE(what.find("lattice speed"), std::string::npos);
  EXPECT_NE(what.find("raise fluid.tau"), std::string::npos);  // a runaway: more viscosity helps
}

TEST(FluidValidation, WatchdogOnAPressureDropSaysLowerTau) {
  // A slow pressure-driven pipe whose density leaves the watchdog's bound (δρ/ρ ∝ (τ − ½)²):
  // the stop must say to lower τ, not to raise it (as the paper's pipe at τ = 1.5 once read).
  // The inlet velocity ×17 needs δρ = 9.3 % for its steady Δp at τ = 0.8 (just inside check's
  // refusal), and the start from rest overshoots it (ρ/ρ_f − 1 ≈ 0.22 at step 10) while the
  // lattice speed stays ≈ 0.004, far below its bound.
  const auto t0 = std::chrono::steady_clock::now();
  const auto d =
      load("pipe_inlet_3d.toml", {"fluid.inlet.velocity=0.0496", "fluid.initial=\"rest\""});
  std::string what;
  try {
    run(d, {.watchdog_every = 10});
  } catch (const WatchdogError& e) {
    what = e.what();
  }
  print_validation("watchdog_pressure_drop", what.empty() ? 1.0 : 0.0,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                   fmt::format("message=\"{}\"", what.substr(0, 80)));
  ASSERT_FALSE(what.empty()) << "the watchdog did not trip";
  EXPECT_NE(what.find("lower fluid.tau"), std::string::npos) << what;
  EXPECT_EQ(what.find("raise fluid.tau"), std::string::npos) << what;
}

}  // namespace
}  // namespace lbdem::fluid::testing
