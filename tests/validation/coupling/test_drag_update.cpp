// coupling.drag_update = "fluid_step" (docs/coupling.md, "Drag update"): the closure's K_p is
// evaluated once per fluid step, at the slip of the particle's first sub-step, and held for the
// fluid step (what CFDEM does over a coupling interval, with the drag kick still implicit in v).
// With a slip-dependent closure (Beetstra) that is what lets the multi-rate windows open in the
// paper's 3D two-way pipe (issue 8). Guards, on the bench's pipe (R = 0.125 mm, 25 nodes across,
// two-way, Beetstra, Peskin-4, 4 filter passes, the paper's particles at volume fraction 0.05)
// shortened to L = 4R (≈ 2 300 particles), over 30 fluid steps (1 860 DEM sub-steps):
//  1. fluid_step against sub_step (the default), both single-rate: the particles' positions agree
//     to the K change that holding it for a fluid step implies. At Re_p ~ 1e-5 Beetstra's slip
//     term, 0.413 Re_p/(24 ε²)·(…), changes K by ~1e-7 relative while the slip relaxes within a
//     fluid step, so the positions differ by far less than 1e-6 d: measured 3.8e-9 d, asserted
//     ≤ 1.5e-8 d (4×; a K kept from the first fluid step on gives 1.9e-8), and the fluid's mean
//     velocity ≤ 1e-8 relative.
//  2. fluid_step with multi-rate against fluid_step single-rate: positions within 5e-10 d
//     (measured 4.6e-11 d, 11×), the same contact count, and the windows really opened (free
//     share > 0.5); with sub_step none opens (K depends on v).
// (Both bounds were 1e-6 d, 260× and 22 000× the measured values: a stale K passed the first, a
// constant-force free flight, ψ = 1/2, at 7.8e-7 d the second.)
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "coupled_case.hpp"
#include "lbdem/scene/registry.hpp"

using namespace lbdem;
using namespace lbdem::coupling::testing;

namespace {

constexpr double kR = 1.25e-4, kD = 1e-5, kL = 4 * kR;
constexpr long kSteps = 30;

struct PipeRun {
  std::vector<std::array<double, 3>> x;  ///< final positions by particle id
  double free_share = 0, wall_s = 0, ux = 0;
  long windows = 0, contacts = 0;
  std::size_t n = 0;
};

PipeRun run_pipe(const std::string& update, bool multirate) {
  Threads one(1);
  Coupled c = Coupled::from_text(
      scene::channel_bench_deck("pipe3d", kSteps),
      {fmt::format("geometry.length={:.17g}", kL), "coupling.drag_update=\"" + update + "\"",
       fmt::format("particles.time_step.multirate={}", multirate),
       // one fluid step per loop step: this test is about holding K within it (the coupling
       // interval, auto with fluid_step, is tools/interval_study.py's and test_two_way's)
       "coupling.interval=1"});
  c.initialize();
  c.run(kSteps);
  PipeRun r;
  const dem::ParticleStore& p = c.store();
  r.n = p.size();
  r.x.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    r.x.at(static_cast<std::size_t>(p.id[i])) = {p.x[i], p.y[i], p.z[i]};
  const auto& m = c.particles().solver().multirate_stats();
  r.free_share = m.busy + m.free > 0 ? m.free / (m.busy + m.free) : 0;
  r.windows = m.windows;
  r.contacts = static_cast<long>(c.particles().solver().stats().contacts);
  r.ux = c.series().at("mean_velocity");
  r.wall_s = c.wall_s;
  return r;
}

/// Largest position difference in particle diameters (x periodic: nearest image).
double max_diff(const PipeRun& a, const PipeRun& b) {
  double e = 0;
  for (std::size_t i = 0; i < a.x.size() && i < b.x.size(); ++i) {
    double dx = a.x[i][0] - b.x[i][0];
    dx -= kL * std::round(dx / kL);
    const double d = std::sqrt(dx * dx + std::pow(a.x[i][1] - b.x[i][1], 2) +
                               std::pow(a.x[i][2] - b.x[i][2], 2));
    e = std::max(e, d / kD);
  }
  return e;
}

}  // namespace

TEST(DragUpdate, FluidStepHoldsKWithinItsToleranceAndOpensMultirateWindows) {
  const PipeRun sub = run_pipe("sub_step", false);
  const PipeRun held = run_pipe("fluid_step", false);
  const PipeRun fast = run_pipe("fluid_step", true);
  const PipeRun sub_mr = run_pipe("sub_step", true);
  ASSERT_GT(sub.n, 2000u);
  ASSERT_EQ(sub.n, held.n);
  ASSERT_EQ(held.n, fast.n);

  const double e_held = max_diff(held, sub), e_fast = max_diff(fast, held);
  const double e_u = std::abs(held.ux - sub.ux) / std::abs(sub.ux);
  print_validation(
      "drag_update_fluid_step_vs_sub_step", e_held, held.wall_s,
      fmt::format("max_dx_over_d={:.3g} fluid_ux_rel={:.3g} n={} sub_step_wall_s={:.2f}", e_held,
                  e_u, held.n, sub.wall_s));
  print_validation(
      "drag_update_fluid_step_multirate_vs_single_rate", e_fast, fast.wall_s,
      fmt::format("max_dx_over_d={:.3g} free_share={:.3f} windows={} "
                  "single_rate_wall_s={:.2f} sub_step_multirate_free_share={:.3f}",
                  e_fast, fast.free_share, fast.windows, held.wall_s, sub_mr.free_share));
  EXPECT_LE(e_held, 1.5e-8) << "K held for the fluid step moved the particles by more than the "
                               "closure's slip dependence allows";
  EXPECT_LE(e_u, 1e-8);
  EXPECT_LE(e_fast, 5e-10) << "multi-rate vs single-rate (both fluid_step), max |Δx|/d";
  EXPECT_EQ(fast.contacts, held.contacts);
  EXPECT_GT(fast.free_share, 0.5) << "no multi-rate windows opened: nothing tested";
  EXPECT_GT(fast.windows, 0);
  EXPECT_EQ(sub_mr.windows, 0) << "sub_step: K depends on v, no window may open";
}
