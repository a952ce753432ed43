// Plane Poiseuille flow (physics.md §2.3, §6): TRT Λ = 3/16 is exact with halfway
// bounce-back; BGK has the wall slip u_s = (2/3)(Λ − 3/16) G/ν, Λ = (τ − ½)², so its error
// falls as 1/N² (observed order 2).
#include <gtest/gtest.h>

#include "fluid_case.hpp"

namespace lbdem::fluid::testing {
namespace {

TEST(FluidValidation, PoiseuilleTrtExact) {
  for (double tau : {0.6, 0.8, 1.5}) {
    const auto r = run("poiseuille_2d.toml", channel(8, {fmt::format("fluid.tau={}", tau)}),
                       {.max_steps = 200000, .check_every = 1000, .tol = 1e-12});
    print_validation(fmt::format("poiseuille_trt_H8_tau{}", tau), r["l2_error"], r.wall_s,
                     fmt::format("linf={:.3g} mass_drift={:.3g} steps={}", r["linf_error"],
                                 r["mass_drift"], r.steps));
    EXPECT_LE(r["l2_error"], 1e-8) << "tau " << tau;
    EXPECT_LE(r["mass_drift"], 1e-12);
  }
}

TEST(FluidValidation, PoiseuilleBgkOrder) {
  for (double tau : {0.6, 1.0}) {
    std::vector<double> ns, errs;
    for (int n : {8, 16, 32, 64}) {
      const auto r = run("poiseuille_2d.toml",
                         channel(n, {"fluid.collision=\"bgk\"", fmt::format("fluid.tau={}", tau)}),
                         {.max_steps = 2000000, .check_every = 1000, .tol = 1e-11});
      // slip prediction (physics.md §2.3): relative L2 error of the parabola with a slip u_s
      const double lambda = (tau - 0.5) * (tau - 0.5);
      const double predicted = 16.0 / 3.0 * std::abs(lambda - 3.0 / 16.0) / (n * n);
      print_validation(fmt::format("poiseuille_bgk_tau{}_H{}", tau, n), r["l2_error"], r.wall_s,
                       fmt::format("slip_estimate={:.3g} steps={}", predicted, r.steps));
      ns.push_back(n);
      errs.push_back(r["l2_error"]);
    }
    const double order = observed_order(ns, errs);
    print_validation(fmt::format("poiseuille_bgk_tau{}_order", tau), order, 0.0);
    EXPECT_GE(order, 1.8);
    EXPECT_LE(order, 2.2);
  }
}

}  // namespace
}  // namespace lbdem::fluid::testing
