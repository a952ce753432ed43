// 2D Taylor–Green vortex decay in a doubly periodic box (physics.md §6): second order.
#include <gtest/gtest.h>

#include "fluid_case.hpp"

namespace lbdem::fluid::testing {
namespace {

TEST(FluidValidation, TaylorGreenOrder) {
  std::vector<double> ns, errs;
  for (int n : {16, 32, 64}) {
    const auto r = run("taylor_green_2d.toml", {fmt::format("geometry.cells_across={}", n)});
    print_validation(fmt::format("taylor_green_N{}", n), r["l2_error"], r.wall_s,
                     fmt::format("steps={} mass_drift={:.3g}", r.steps, r["mass_drift"]));
    ns.push_back(n);
    errs.push_back(r["l2_error"]);
    EXPECT_LE(r["mass_drift"], 1e-12);  // periodic domain: mass exact
  }
  const double order = observed_order(ns, errs);
  print_validation("taylor_green_order", order, 0.0);
  EXPECT_GE(order, 1.9);
  EXPECT_LE(order, 2.1);
}

}  // namespace
}  // namespace lbdem::fluid::testing
