// Guards of the implicit aggregates (issue 16, docs/dem.md "Implicit aggregates") at the solver
// level, the paper's particles (d = 10 µm, ρ_p = 2600 kg/m³, E* = 6.5 MPa, φ = 15000, e = 0.5):
//  1. Pull-off: a particle adhered to a frozen one, loaded by a body force ramped slowly from
//     0.90 to 1.02 F_c, detaches at the same time as in the plain single-rate run (within one
//     contact step: its velocity one loop step after the break differs by less than the load's
//     acceleration times one contact step), and below pull-off (ramp to 0.97 F_c) both stay
//     adhered at the same overlap. The islands really take the adhered phase.
//  2. Impact on an island: a chain of three particles anchored to a frozen one (an aggregate
//     held by a deposit, at rest: an island), hit by a fourth particle (3D: also out of the
//     chain's plane): the impactor's trajectory and the chain's response stay within 1e-6 d of
//     the run without islands through the impact; afterwards the new aggregate is an island
//     again and differs by the backward Euler step's first-order error (bounded below).
// Both in 2D and in 3D (the solver's 2- and 3-unknown blocks).
#include <gtest/gtest.h>
#include <omp.h>

#include <array>
#include <cmath>
#include <vector>

#include "../validation_line.hpp"
#include "lbdem/dem/contact/kernels/damping.hpp"
#include "lbdem/dem/dem_solver.hpp"

using namespace lbdem;
using namespace lbdem::dem;
using lbdem::test::print_validation;

namespace {

constexpr Real kR = 5e-6, kRho = 2600, kE = 6.5e6, kGamma = 8.29446e-4;
constexpr Real kDt = 5e-8;  // s: below the paper decks' 8e-8 s contact step
constexpr long kSub = 31;   // sub-steps per loop step (the 2D decks' fluid step)

DemConfig config(int dim) {
  DemConfig c;
  c.dimension = dim;
  c.lo = {-2e-4, -2e-4, dim == 3 ? -2e-4 : 0.0};
  c.hi = {2e-4, 2e-4, dim == 3 ? 2e-4 : 0.0};
  c.choice = ContactChoice{true, true, false, false, false, false};
  c.pair.E = kE;
  c.pair.gamma = kGamma;
  c.pair.alpha = std::sqrt(2.0) * contact::tsuji_alpha(0.5);
  c.pair.break_ratio = -1;
  c.pair.locate = true;
  c.pair.predict = true;
  c.wall = c.pair;
  c.dt = kDt;
  c.skin = 1e-6;
  c.max_radius = kR;
  return c;
}

Real mass() {
  return kRho * 4.0 / 3.0 * kPi * kR * kR * kR;
}

contact::JkrConstants pair_jkr() {
  return contact::jkr_constants(0.5 * kR, kE, kGamma);
}

/// Equilibrium centre distance of an unloaded adhered pair (F = 0: s = 1, δ = 6^{1/3}·2/3·δ_c).
Real rest_distance() {
  return 2 * kR - contact::kCbrt6 * (2.0 / 3.0) * pair_jkr().delta_c;
}

std::size_t slot(const ParticleStore& p, std::int64_t id) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id) return i;
  return p.size();
}

struct PullOff {
  long break_step = -1;  ///< loop step in which the contact broke (-1: never)
  Real v_after = 0;      ///< m/s, the pulled particle's speed at the end of that loop step
  Real delta_end = 0;    ///< m, final overlap (no break)
  double island = 0;     ///< particle-steps taken by island steps
  long rejects = 0;
};

PullOff pull_off(bool islands, Real to, int dim) {
  DemSolver s(config(dim));
  s.set_multirate(islands);
  s.set_islands(islands);
  const Real m = mass(), Fc = pair_jkr().F_c;
  s.particles().add(0, 0, 0, 0, 0, 0, 0, kR, kRho, kFrozen);
  s.particles().add(1, 0, rest_distance(), 0, 0, 0, 0, kR, kRho, 0);
  s.initialize();
  const long ramp = 3000, hold = 1000;
  PullOff out;
  for (long k = 0; k < ramp + hold; ++k) {
    const Real f = 0.90 + (to - 0.90) * std::min<Real>(1, Real(k) / Real(ramp));
    s.set_gravity(V3{0, f * Fc / m, 0});
    s.advance(kSub);
    const auto pr = s.probe_pair(0, 1);
    if (!pr.active && out.break_step < 0) {
      out.break_step = k;
      const ParticleStore& p = s.particles();
      out.v_after = p.vy[slot(p, 1)];
      break;
    }
    out.delta_end = pr.delta;
  }
  out.island = s.multirate_stats().island;
  out.rejects = s.multirate_stats().island_rejects;
  return out;
}

}  // namespace

TEST(Islands, PullOffAtTheSingleRateTime) {
  omp_set_num_threads(1);
  for (const int dim : {2, 3}) {
    SCOPED_TRACE(dim == 2 ? "2D" : "3D");
    const PullOff ref = pull_off(false, 1.02, dim), isl = pull_off(true, 1.02, dim);
    const Real g = 1.02 * pair_jkr().F_c / mass();
    ASSERT_GE(ref.break_step, 0) << "the single-rate run did not detach: nothing tested";
    EXPECT_EQ(isl.break_step, ref.break_step);
    // After the break the particle accelerates at g: a break Δt later gives g·Δt less speed.
    const Real dv = std::abs(isl.v_after - ref.v_after);
    EXPECT_LE(dv, g * kDt) << "break time differs by more than one contact step";
    EXPECT_GT(isl.island, 1000) << "the adhered phase took no island steps";
    EXPECT_EQ(isl.rejects, 0);
    const PullOff ref2 = pull_off(false, 0.97, dim), isl2 = pull_off(true, 0.97, dim);
    EXPECT_LT(ref2.break_step, 0);
    EXPECT_LT(isl2.break_step, 0);
    const Real dc = pair_jkr().delta_c;
    EXPECT_LE(std::abs(isl2.delta_end - ref2.delta_end), 1e-6 * dc)
        << "held below pull-off: overlaps " << isl2.delta_end / dc << " vs " << ref2.delta_end / dc
        << " δ_c";
    fmt::print(
        "{}D pull-off: break at loop step {} (single-rate) / {} (islands); speed after {:.12g} / "
        "{:.12g} "
        "m/s, |Δv|/(g dt) = {:.3g}; island particle-steps {:.0f}; held at 0.97 F_c: δ/δ_c {:.9g} / "
        "{:.9g}\n",
        dim, ref.break_step, isl.break_step, ref.v_after, isl.v_after, dv / (g * kDt), isl.island,
        ref2.delta_end / dc, isl2.delta_end / dc);
    print_validation(dim == 2 ? "islands_pull_off" : "islands_pull_off_3d", dv / (g * kDt), 0.0,
                     fmt::format("break_step={} held_delta_diff={:.3g}", ref.break_step,
                                 std::abs(isl2.delta_end - ref2.delta_end) / dc));
  }
}

namespace {

struct Impact {
  std::vector<std::vector<std::array<Real, 3>>> x;  ///< per loop step: positions by id
  long touch = -1;                                  ///< loop step that ends with the impact
  double island = 0, island_before = 0;
  long rejects = 0;
  long contacts = 0;
};

Impact impact(bool islands, int dim) {
  DemSolver s(config(dim));
  s.set_multirate(islands);
  s.set_islands(islands);
  const Real L = rest_distance();
  s.particles().add(0, 0, 0, 0, 0, 0, 0, kR, kRho, kFrozen);
  for (int k = 1; k <= 3; ++k) s.particles().add(k, k * L, 0, 0, 0, 0, 0, kR, kRho, 0);
  // the impactor, 2 d from the chain's end, 0.3 d off its axis, at 5 cm/s toward it (the
  // impact after ≈ 4e-4 s, loop step ≈ 260)
  // (3D: also 0.2 d out of the chain's plane)
  s.particles().add(4, 3 * L + 2 * kR + 2e-5, 3e-6, dim == 3 ? 2e-6 : 0.0, -0.05, 0, 0, kR, kRho,
                    0);
  s.initialize();
  Impact out;
  for (long k = 0; k < 600; ++k) {
    s.advance(kSub);
    const ParticleStore& p = s.particles();
    std::vector<std::array<Real, 3>> x(5);
    for (std::size_t i = 0; i < p.size(); ++i)
      x[static_cast<std::size_t>(p.id[i])] = {p.x[i], p.y[i], p.z[i]};
    out.x.push_back(x);
    if (out.touch < 0 && s.stats().contacts > 3) {
      out.touch = k;
      out.island_before = s.multirate_stats().island;
    }
  }
  out.island = s.multirate_stats().island;
  out.rejects = s.multirate_stats().island_rejects;
  out.contacts = s.stats().contacts;
  return out;
}

}  // namespace

TEST(Islands, ImpactOnAnIslandAsWithoutIslands) {
  omp_set_num_threads(1);
  for (const int dim : {2, 3}) {
    SCOPED_TRACE(dim == 2 ? "2D" : "3D");
    const Impact ref = impact(false, dim), isl = impact(true, dim);
    ASSERT_GE(ref.touch, 0) << "no impact: nothing tested";
    EXPECT_EQ(isl.touch, ref.touch);
    auto err_at = [&](long k) {
      double e = 0;
      for (std::size_t id = 0; id < 5; ++id)
        for (int c = 0; c < 3; ++c)
          e = std::max(
              e, double(std::abs(isl.x[std::size_t(k)][id][c] - ref.x[std::size_t(k)][id][c]) /
                        (2 * kR)));
      return e;
    };
    double err_impact = 0;
    for (long k = 0; k <= ref.touch + 1; ++k) err_impact = std::max(err_impact, err_at(k));
    const double err_end = err_at(long(ref.x.size()) - 1);
    EXPECT_GT(isl.island_before, 100) << "the chain never was an island before the impact";
    EXPECT_EQ(isl.rejects, 0);
    EXPECT_EQ(isl.contacts, ref.contacts);
    // Up to the loop step after the touch the island is exact (at rest, then busy): the
    // impactor's path and the chain's response agree as the free flights do.
    EXPECT_LE(err_impact, 1e-6) << "max |Δx|/d through the impact";
    // Afterwards the five-particle aggregate swings about its anchor with free hinges and, once
    // its contacts have settled, is an island again: its backward Euler steps damp the contacts'
    // last oscillation at once and lag the swing to first order (measured 3.6e-3 d in 2D and
    // 7.3e-3 d in 3D over the ≈ 335 loop steps after the impact, ωh ≈ 2.5e-3 per window);
    // asserted at 2-3x that.
    EXPECT_LE(err_end, 1.5e-2) << "max |Δx|/d at the end";
    fmt::print(
        "{}D impact on an island: touch at loop step {} / {}; contacts {} / {}; max |Δx|/d through "
        "the "
        "impact {:.3g}, {} loop steps later {:.3g}; island particle-steps before the impact "
        "{:.0f}, "
        "in all {:.0f}\n",
        dim, ref.touch, isl.touch, ref.contacts, isl.contacts, err_impact,
        long(ref.x.size()) - 1 - ref.touch, err_end, isl.island_before, isl.island);
    print_validation(dim == 2 ? "islands_impact" : "islands_impact_3d", err_impact, 0.0,
                     fmt::format("after_impact={:.3g}", err_end));
  }
}
