// Hagen–Poiseuille flow in the cylindrical pipe (physics.md §2.5, §6): staircase (halfway)
// bounce-back is first order and erratic in R; linear Bouzidi is second order.
#include <gtest/gtest.h>

#include "fluid_case.hpp"

namespace lbdem::fluid::testing {
namespace {

std::vector<std::string> pipe(int R, const std::string& walls,
                              std::vector<std::string> extra = {}) {
  extra.push_back(fmt::format("geometry.cells_across={}", 2 * R));
  extra.push_back(fmt::format("geometry.length={}", 8 * 0.125e-3 / R));  // 8 cells along x
  extra.push_back(fmt::format("fluid.walls=\"{}\"", walls));
  return extra;
}

TEST(FluidValidation, PipeStaircaseAndInterpolated) {
  const std::vector<int> radii{4, 8, 16, 32};
  for (const std::string walls : {"bounce_back", "interpolated"}) {
    std::vector<double> ns, errs;
    double err16 = 0;
    for (int R : radii) {
      // converged to well below each scheme's own error (staircase ~1e-2, Bouzidi ~1e-4)
      const double tol = walls == "bounce_back" ? 1e-6 : 1e-7;
      const auto r = run("pipe_3d.toml", pipe(R, walls),
                         {.max_steps = 400000, .check_every = 500, .tol = tol});
      print_validation(fmt::format("pipe_{}_R{}", walls, R), r["l2_error"], r.wall_s,
                       fmt::format("flux_error={:.3g} linf={:.3g} steps={}", r["flux_error"],
                                   r["linf_error"], r.steps));
      EXPECT_TRUE(r.converged) << walls << " R " << R;
      ns.push_back(R);
      errs.push_back(r["l2_error"]);
      if (R == 16) err16 = r["l2_error"];
    }
    const double order = observed_order(ns, errs);
    print_validation(fmt::format("pipe_{}_order", walls), order, 0.0);
    if (walls == "interpolated") {
      EXPECT_GE(order, 1.8);
      EXPECT_LE(err16, 0.01);
    }
  }
}

// Issue item 8: a pipe at τ = 0.505 with TRT stays stable and within 2 % of analytic.
TEST(FluidValidation, PipeLowTauTrt) {
  const auto r = run("pipe_3d.toml", pipe(6, "interpolated", {"fluid.tau=0.505"}),
                     {.max_steps = 400000, .check_every = 1000, .tol = 1e-7});
  print_validation("pipe_trt_tau0.505_R6", r["l2_error"], r.wall_s,
                   fmt::format("steps={}", r.steps));
  EXPECT_LE(r["l2_error"], 0.02);
}

}  // namespace
}  // namespace lbdem::fluid::testing

namespace lbdem::fluid::testing {
namespace {

// Single-precision populations (stored as f − w_i): the error cost against double.
TEST(FluidValidation, SinglePrecisionCost) {
  for (const std::string deck : {"pipe_3d.toml", "channel_inlet_2d.toml"}) {
    std::vector<std::string> over =
        deck == "pipe_3d.toml" ? pipe(8, "interpolated") : std::vector<std::string>{};
    const Control ctl{.max_steps = 400000, .check_every = 500, .tol = 1e-7};
    auto od = over, os = over;
    od.push_back("fluid.precision=\"double\"");
    os.push_back("fluid.precision=\"single\"");
    const auto d = run(deck, od, ctl), s = run(deck, os, ctl);
    const double cost = std::abs(s["l2_error"] - d["l2_error"]);
    print_validation("single_precision_" + deck.substr(0, deck.find('.')), s["l2_error"], s.wall_s,
                     fmt::format("double_error={:.6g} double_wall_s={:.3f} difference={:.3g}",
                                 d["l2_error"], d.wall_s, cost));
    EXPECT_LE(cost, 0.01 * d["l2_error"] + 1e-6);
  }
}

}  // namespace
}  // namespace lbdem::fluid::testing
