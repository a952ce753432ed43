// Volume-averaged (Guo–Zhao) fluid: the Brinkman channel against its analytic profile, a
// porous layer beside free fluid, and a dense, stiff bed at τ = 0.51 (implicit drag).
#include <gtest/gtest.h>

#include "fluid_case.hpp"

namespace lbdem::fluid::testing {
namespace {

TEST(FluidValidation, BrinkmanChannel) {
  // Stokes-like (Da = 1e-2, the deck) and Darcy-like (Da = 1e-4) regimes
  for (double K : {6.25e-10, 6.25e-12}) {
    const auto r =
        run("brinkman_2d.toml", channel(40, {fmt::format("porosity.permeability={}", K)}),
            {.max_steps = 400000, .check_every = 500, .tol = 1e-10});
    const double da = K / (0.25e-3 * 0.25e-3);
    print_validation(fmt::format("brinkman_N40_Da{:g}", da), r["l2_error"], r.wall_s,
                     fmt::format("steps={}", r.steps));
    EXPECT_TRUE(r.converged);
    EXPECT_LE(r["l2_error"], 0.01);
  }
}

TEST(FluidValidation, PorousLayerBesideFreeFluid) {
  // lower half porous (ε = 0.5, Da = 1e-3), upper half free: reaches a steady state, mass
  // exact (no analytic reference here)
  const auto r = run("brinkman_2d.toml",
                     channel(40, {"porosity.region=\"band\"", "porosity.band=[0.0, 0.125e-3]",
                                  "porosity.fraction=0.5", "porosity.permeability=6.25e-11",
                                  "fluid.initial=\"rest\"", "fluid.reference=\"none\""}),
                     {.max_steps = 400000, .check_every = 500, .tol = 1e-9});
  print_validation("porous_layer_N40", r.converged ? 0.0 : 1.0, r.wall_s,
                   fmt::format("steps={} mass_drift={:.3g}", r.steps, r["mass_drift"]));
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r["mass_drift"], 1e-12);
}

TEST(FluidValidation, DenseStiffBedStable) {
  // ε = 0.36, K from Ergun with d = dx/2 (εν/K ≫ 1 per step), TRT at τ = 0.51: the implicit
  // velocity keeps it stable for 10⁴ steps; far from the walls u → Darcy G K/ν.
  const auto r =
      run("brinkman_2d.toml",
          channel(16, {"porosity.fraction=0.36", "porosity.permeability=1.0e-14", "fluid.tau=0.51",
                       "fluid.initial=\"rest\"", "fluid.body_force=[1.0e5, 0.0]"}),
          {.max_steps = 10000, .watchdog_every = 100});
  print_validation("dense_stiff_eps0.36_tau0.51", r["l2_error"], r.wall_s,
                   fmt::format("steps={}", r.steps));
  EXPECT_EQ(r.steps, 10000);
  EXPECT_TRUE(std::isfinite(r["l2_error"]));
  EXPECT_LE(r["l2_error"], 0.01);
}

}  // namespace
}  // namespace lbdem::fluid::testing
