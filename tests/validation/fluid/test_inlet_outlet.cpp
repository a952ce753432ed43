// Pressure-driven flow with a velocity inlet and a pressure outlet (non-equilibrium
// extrapolation): the pressure drop over the developed section against 12 μŪL/H² (channel)
// and 8 μŪL/R² (pipe), and stability in every combination of wall, inlet profile and start.
#include <gtest/gtest.h>

#include "fluid_case.hpp"

namespace lbdem::fluid::testing {
namespace {

TEST(FluidValidation, ChannelInletOutletPressureDrop) {
  const auto r = run("channel_inlet_2d.toml", {"geometry.cells_across=20"},
                     {.max_steps = 400000, .check_every = 500, .tol = 1e-9});
  print_validation("channel_inlet_dp_N20", r["dp_error"], r.wall_s,
                   fmt::format("l2_error={:.3g} steps={}", r["l2_error"], r.steps));
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r["dp_error"], 0.01);
}

TEST(FluidValidation, PipeInletOutletPressureDrop) {
  const auto r = run("pipe_inlet_3d.toml", {"geometry.cells_across=16", "fluid.tau=0.65"},
                     {.max_steps = 400000, .check_every = 500, .tol = 1e-9});
  print_validation("pipe_inlet_dp_D16", r["dp_error"], r.wall_s,
                   fmt::format("l2_error={:.3g} steps={}", r["l2_error"], r.steps));
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r["dp_error"], 0.01);
}

// Every wall × inlet profile × start runs stable (OpenLB's variants fail here with
// bounce-back at N ≥ 40 in 2D and with Bouzidi at N ≥ 20 in 3D) and reaches the right Δp.
TEST(FluidValidation, InletOutletStableInEveryCombination) {
  struct Combo {
    std::string deck;
    int n;
    std::string walls;
  };
  const std::vector<Combo> combos{{"channel_inlet_2d.toml", 40, "bounce_back"},
                                  {"pipe_inlet_3d.toml", 20, "bounce_back"},
                                  {"pipe_inlet_3d.toml", 20, "interpolated"}};
  // plug inlet from rest (the hardest start) and developed inlet from the developed state
  const std::vector<std::pair<std::string, std::string>> drives{{"uniform", "rest"},
                                                                {"developed", "developed"}};
  for (const auto& c : combos)
    for (const auto& [profile, start] : drives) {
      {
        const std::string name =
            fmt::format("inlet_stable_{}_N{}_{}_{}_{}", c.deck.substr(0, c.deck.find('_')), c.n,
                        c.walls, profile, start);
        CaseResult r;
        EXPECT_NO_THROW(r = run(c.deck,
                                {fmt::format("geometry.cells_across={}", c.n),
                                 fmt::format("fluid.walls=\"{}\"", c.walls),
                                 fmt::format("fluid.inlet.profile=\"{}\"", profile),
                                 fmt::format("fluid.initial=\"{}\"", start)},
                                {.max_steps = 200000, .check_every = 500, .tol = 1e-6}))
            << name;
        print_validation(name, r["dp_error"], r.wall_s,
                         fmt::format("l2_error={:.3g} steps={}", r["l2_error"], r.steps));
        EXPECT_TRUE(std::isfinite(r["dp_error"])) << name;
        // staircase pipe: its effective radius differs from R by a few % (physics.md §6);
        // plug inlet: the entrance region reaches the first measurement plane
        EXPECT_LE(r["dp_error"], 0.05) << name;
      }
    }
}

}  // namespace
}  // namespace lbdem::fluid::testing
