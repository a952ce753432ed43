// Accuracy guards of the multi-rate sub-steps (issue 8, docs/dem.md, "Multi-rate sub-steps"): the
// fast path gives the answers of the plain single-rate step.
//  1. Two particles in the developed channel flow, at heights 0.6 d apart, the faster one
//     catching up (shear-induced approach), touching and sticking (φ = 15000, E* = 6.5 MPa, the
//     paper's particles), released at rest: the multi-rate run touches at the same fluid step as
//     the single-rate run and its trajectories stay within a tenth of the integration error (the
//     single-rate run at a 10× smaller step against the single-rate run) of the single-rate ones.
//  2. The 2D bench scene (≈ 640 particles, random fill, freeze walls) settling under 10 g so that
//     particles reach the bottom wall and freeze within the slice: the multi-rate run stays on
//     the single-rate trajectories over a slice in which contacts form and particles freeze
//     (positions within 1e-6 d), it really took free flights, and it is bitwise the same on 1
//     and 2 threads.
//  3. The same scene over 0.06 s at E*/100 (the quick decks' stiffness: aggregates form within a
//     test's time), five seeds: per seed, the multi-rate run's aggregate-size distribution
//     (singlets, doublets, 3–4, ≥ 5) and wall-attached count stay within the scatter of the
//     single-rate runs over the five seeds (the runs part ways by chaos once contacts form, so
//     the statistics, not the trajectories, must agree). Measured: every count equal, seed by
//     seed; asserted so.
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "../validation_line.hpp"
#include "lbdem/dem/particle_module.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/simulation.hpp"

using namespace lbdem;
using lbdem::test::print_validation;

namespace {

constexpr double kH = 2.5e-4, kD = 1e-5, kU = 2.9167e-3, kMu = 1e-3;
constexpr double kGamma = 8.29446e-4;  // φ = 15000 (γ = φ ρ_p U² R*, R* = r/2)
/// Free flights alone: no islands, one drag refresh per fluid step (the tests of the exact
/// flights; the islands and the interval have their own guards below).
const char* const kFreeOnly[2] = {"particles.time_step.implicit_aggregates=false",
                                  "coupling.interval=\"1\""};

/// The 2D channel (periodic along x) in the paper's one-way setting; `particles` is the init.
std::string channel_deck(double length, const std::string& init, const std::string& extra = {},
                         double modulus = 6.5e6) {
  return fmt::format(R"(
[simulation]
dimension = 2
steps = 1
seed = 3
[geometry]
shape = "channel"
length = {L:.17g}
height = {H:.17g}
periodic = ["x"]
cells_across = 50
[fluid]
density = 1000.0
viscosity = {mu}
tau = 0.8
body_force = [{G:.17g}, 0.0]
initial = "developed"
[particles]
diameter = {d}
density = 2600.0
effective_modulus = {E}
poisson_ratio = 0.3
surface_energy = {gamma}
restitution = 0.5
[particles.contact]
tangential = "none"
rolling = "none"
twisting = "none"
[particles.walls]
adhesion = true
freeze = true
{init}
{extra}
[coupling]
mode = "one_way"
fluid_field = "analytic"
drag = "stokes"
initial_velocity = "fluid"
[output]
vtk = false
)",
                     fmt::arg("L", length), fmt::arg("H", kH), fmt::arg("mu", kMu),
                     fmt::arg("G", 12 * kMu * kU / (kH * kH)), fmt::arg("d", kD),
                     fmt::arg("gamma", kGamma), fmt::arg("init", init), fmt::arg("extra", extra),
                     fmt::arg("E", modulus));
}

struct Run {
  scene::Deck deck;
  scene::Scene s;
  dem::DemSolver& solver() { return dynamic_cast<dem::ParticleModule&>(*s.particles).solver(); }
};

Run make(const std::string& toml, const std::vector<std::string>& set) {
  Run r{scene::Deck::from_string(toml, scene::full_schema(), set, "<test>"), {}};
  r.s = scene::build_scene(r.deck);
  r.s.initialize();
  return r;
}

/// Positions by particle id.
std::vector<std::array<double, 3>> positions(dem::DemSolver& s) {
  const auto& p = s.particles();
  std::vector<std::array<double, 3>> x(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    x.at(static_cast<std::size_t>(p.id[i])) = {p.x[i], p.y[i], p.z[i]};
  return x;
}

struct PairRun {
  std::vector<std::array<double, 4>> traj;  ///< per fluid step: x_a, y_a, x_b, y_b
  long contact_step = -1;                   ///< first fluid step that ends in contact
  double free_share = 0, wall_s = 0, dt = 0;
  long sub = 0;
};

PairRun pair_run(bool multirate, double dt_dem, long steps) {
  // A (id 0) at y = 0.30 H, B (id 1) 1.4 d downstream and 0.6 d nearer the wall: A is faster
  // (Poiseuille shear ≈ 1.44 U d/H relative speed) and reaches B after ≈ 0.04 s.
  const double ya = 0.30 * kH, yb = ya - 0.6 * kD, x0 = 0.5 * kH;
  const std::string init = fmt::format(R"([particles.init]
mode = "list"
positions = [{:.17g}, {:.17g}, {:.17g}, {:.17g}]
)",
                                       x0, ya, x0 + 1.4 * kD, yb);
  // Released at rest (not at the fluid velocity): the pair accelerates to the flow over its
  // τ_p = 14 µs (≈ 6 fluid steps), so the first windows' free flights carry the drag term
  // e·K(u − v) that a tracer at its terminal velocity never has.
  // Free flights alone (islands off), one drag refresh per fluid step: what this test guards.
  std::vector<std::string> set = {fmt::format("particles.time_step.multirate={}", multirate),
                                  "coupling.initial_velocity=\"deck\"", kFreeOnly[0], kFreeOnly[1]};
  if (dt_dem > 0) set.push_back(fmt::format("particles.time_step.dt={:.17g}", dt_dem));
  const auto t0 = std::chrono::steady_clock::now();
  Run r = make(channel_deck(4 * kH, init), set);
  PairRun out;
  out.dt = r.solver().dt();
  out.sub = r.s.n_sub;
  for (long k = 0; k < steps; ++k) {
    r.s.step();
    const auto x = positions(r.solver());
    out.traj.push_back({x[0][0], x[0][1], x[1][0], x[1][1]});
    if (out.contact_step < 0 && r.solver().probe_pair(0, 1).active) out.contact_step = k;
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& m = r.solver().multirate_stats();
  out.free_share = m.busy + m.free > 0 ? m.free / (m.busy + m.free) : 0;
  return out;
}

/// Largest position difference over the trajectory, in particle diameters.
double max_diff(const PairRun& a, const PairRun& b) {
  double e = 0;
  for (std::size_t k = 0; k < a.traj.size() && k < b.traj.size(); ++k)
    for (int c = 0; c < 4; ++c) e = std::max(e, std::abs(a.traj[k][c] - b.traj[k][c]) / kD);
  return e;
}

TEST(Multirate, ShearPairTouchesAndSticksAsTheSingleRateStep) {
  omp_set_num_threads(1);
  const long steps = 24000;  // 0.06 s of fluid steps (2.5 µs): contact at ≈ 0.04 s
  const PairRun single = pair_run(false, 0, steps);
  const PairRun multi = pair_run(true, 0, steps);
  const PairRun fine = pair_run(false, single.dt / 10, steps);
  ASSERT_GT(single.contact_step, 0) << "the pair never touched: the test compares nothing";
  ASSERT_LT(single.contact_step, steps - 4000) << "too little of the stuck pair followed";
  // The pair sticks: in contact at the end, centre distance below d (adhesive overlap).
  const auto& e = single.traj.back();
  EXPECT_LT(std::hypot(e[2] - e[0], e[3] - e[1]), kD);
  const double t_single = double(single.contact_step), t_multi = double(multi.contact_step),
               t_fine = double(fine.contact_step);
  // The same contact step: touching one fluid step late (1/13 482 of the run, which the old
  // relative bound 1e-4 allowed; a first-order free flight x + vT does exactly that) is the very
  // error multi-rate must not make.
  EXPECT_EQ(multi.contact_step, single.contact_step)
      << "contact at fluid step " << t_multi << " vs " << t_single;
  const double err_mr = max_diff(multi, single), err_int = max_diff(fine, single);
  // Multi-rate must be far closer to the single-rate step than the integration error itself
  // (measured 1.3e-8 against 9.1e-7): a tenth of it. Dropping the flight's drag term (x + vT)
  // gives 6.4e-4, the constant-force flight (ψ = 1/2) 5.6e-5, which the old 1e-4 let through.
  EXPECT_GT(err_int, 0.0);
  EXPECT_LE(err_mr, 0.1 * err_int) << "multi-rate vs single-rate, max |Δx|/d over the run";
  EXPECT_GT(multi.free_share, 0.5) << "the multi-rate run took no free flights: nothing tested";
  fmt::print(
      "shear pair: contact at fluid step single {} / multi-rate {} / single dt/10 {};\n"
      "  max |Δx|/d vs single-rate: multi-rate {:.3g}, single dt/10 {:.3g} (integration error)\n"
      "  wall s: single {:.3g}, multi-rate {:.3g} (free share {:.3f}), dt/10 {:.3g}; sub-steps "
      "{} / {}\n",
      single.contact_step, multi.contact_step, fine.contact_step, err_mr, err_int, single.wall_s,
      multi.wall_s, multi.free_share, fine.wall_s, single.sub, fine.sub);
  print_validation("multirate_shear_pair", err_mr, multi.wall_s,
                   fmt::format("single_wall_s={:.4g} integration_error={:.3g} free_share={:.3f} "
                               "contact_step={} contact_step_fine={}",
                               single.wall_s, err_int, multi.free_share, multi.contact_step,
                               static_cast<long>(t_fine)));
}

/// Two particles at the same height 2e-3 d apart along the flow, released at the fluid's
/// velocity: both carried at the same speed, so they never approach. The absolute bound
/// (d_i + the partner's reach ≈ 3 U T = 22 nm per fluid step of 2.5 µs) exceeds their 20 nm gap
/// and would keep both at the contact step; their relative flights (the same v∞, no transient)
/// keep them free. Multi-rate must take those free flights and stay on the single-rate
/// trajectories (exact flights: within 1e-9 d over 400 fluid steps), and the pair must never
/// touch.
TEST(Multirate, NeighboursCarriedTogetherFlyFree) {
  omp_set_num_threads(1);
  const double y = 0.3 * kH, x0 = 0.5 * kH, gap = 2e-3 * kD;
  const std::string init = fmt::format(R"([particles.init]
mode = "list"
positions = [{:.17g}, {:.17g}, {:.17g}, {:.17g}]
)",
                                       x0, y, x0 + kD + gap, y);
  std::vector<std::array<double, 3>> x[2];
  double share = 0;
  bool touched = false;
  for (int mr = 0; mr < 2; ++mr) {
    ::Run r = make(
        channel_deck(4 * kH, init),
        {fmt::format("particles.time_step.multirate={}", mr == 1), kFreeOnly[0], kFreeOnly[1]});
    for (long k = 0; k < 400; ++k) {
      r.s.step();
      touched = touched || r.solver().probe_pair(0, 1).active;
    }
    x[mr] = positions(r.solver());
    if (mr == 1) {
      const auto& m = r.solver().multirate_stats();
      share = m.busy + m.free > 0 ? m.free / (m.busy + m.free) : 0;
    }
  }
  double e = 0;
  for (int i = 0; i < 2; ++i)
    for (int c = 0; c < 2; ++c) e = std::max(e, std::abs(x[1][i][c] - x[0][i][c]) / kD);
  print_validation(
      "multirate_neighbours_carried_together", e, 0.0,
      fmt::format("free_share={:.3f} gap_over_d={:g} touched={}", share, gap / kD, touched));
  EXPECT_FALSE(touched);
  EXPECT_GT(share, 0.9) << "the pair stayed at the contact step: the relative flights unused";
  EXPECT_LE(e, 1e-9) << "multi-rate vs single-rate, max |Δx|/d";
}

struct BenchRun {
  std::vector<std::array<double, 3>> x;
  dem::DemStats stats;
  double free_share = 0, wall_s = 0;
  long early = 0, windows = 0;
};

BenchRun bench_run(bool multirate, int threads, long steps) {
  omp_set_num_threads(threads);
  const auto t0 = std::chrono::steady_clock::now();
  // Gravity 10 g (no buoyancy: Stokes settling ρ_p g d²/(18μ) = 1.4 mm/s, 0.7 d in the 5 ms
  // slice): the particles the random fill put that close to the bottom wall reach it and freeze.
  Run r = make(channel_deck(8 * kH, "[particles.init]\nmode = \"random\"\nsolid_fraction = 0.1\n"),
               {fmt::format("particles.time_step.multirate={}", multirate),
                "particles.gravity=[0.0, -98.1]", kFreeOnly[0], kFreeOnly[1]});
  r.solver().set_adaptive_team(false);
  for (long k = 0; k < steps; ++k) r.s.step();
  BenchRun b;
  b.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  b.x = positions(r.solver());
  b.stats = r.solver().stats();
  const auto& m = r.solver().multirate_stats();
  b.free_share = m.busy + m.free > 0 ? m.free / (m.busy + m.free) : 0;
  b.early = m.early;
  b.windows = m.windows;
  return b;
}

TEST(Multirate, BenchSceneFollowsTheSingleRateStepAndIsThreadIndependent) {
  // 2000 fluid steps = 5 ms: the random fill's closest pairs touch and stick, particles next to
  // the walls freeze.
  const long steps = 2000;
  const BenchRun single = bench_run(false, 1, steps);
  const BenchRun multi = bench_run(true, 1, steps);
  const BenchRun multi2 = bench_run(true, 2, steps);
  omp_set_num_threads(2);
  ASSERT_GT(single.stats.contacts, 0) << "no contact formed: nothing tested";
  ASSERT_GT(single.stats.frozen, 0) << "no particle froze: the freeze path was not tested";
  ASSERT_EQ(single.x.size(), multi.x.size());
  double err = 0;
  long differ = 0;
  for (std::size_t i = 0; i < single.x.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      err = std::max(err, std::abs(single.x[i][c] - multi.x[i][c]) / kD);
      differ += multi.x[i][c] != multi2.x[i][c];
    }
  EXPECT_LE(err, 1e-6) << "multi-rate vs single-rate, max |Δx|/d";
  EXPECT_EQ(single.stats.contacts, multi.stats.contacts);
  EXPECT_EQ(single.stats.frozen, multi.stats.frozen);
  EXPECT_EQ(differ, 0) << "multi-rate: 1 and 2 threads differ";
  EXPECT_GT(multi.free_share, 0.5);
  EXPECT_GT(multi.windows, 0);
  fmt::print(
      "bench scene: {} particles, {} contacts, {} frozen; max |Δx|/d {:.3g}; free share {:.3f}, "
      "{} windows ({} ended early); wall s single {:.3g}, multi-rate {:.3g} (2 threads {:.3g})\n",
      single.x.size(), multi.stats.contacts, multi.stats.frozen, err, multi.free_share,
      multi.windows, multi.early, single.wall_s, multi.wall_s, multi2.wall_s);
  print_validation(
      "multirate_bench_scene", err, multi.wall_s,
      fmt::format("single_wall_s={:.4g} free_share={:.3f} contacts={} frozen={}", single.wall_s,
                  multi.free_share, multi.stats.contacts, multi.stats.frozen));
}

struct AggregateStats {
  std::array<double, 5> v{};  ///< singlets, doublets, 3–4, ≥ 5 (particles in them), wall-attached
  double wall_s = 0;
  long rejects = 0;         ///< island members that left their bounds
  double island_share = 0;  ///< particle-steps taken by island steps
};

/// How a statistics run integrates: the plain single-rate step (one drag refresh per fluid
/// step), free flights only, or the defaults (free flights, islands, automatic interval).
enum class Mode { kSingle, kFree, kDefault };

AggregateStats aggregate_run(Mode mode, int seed, double t_end, double modulus = 6.5e4) {
  omp_set_num_threads(1);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> set = {fmt::format("simulation.end_time={:.17g}", t_end),
                                  fmt::format("simulation.seed={}", seed)};
  if (mode == Mode::kSingle)
    set.insert(set.end(), {"particles.time_step.multirate=false", "coupling.interval=\"1\""});
  if (mode == Mode::kFree) set.insert(set.end(), {kFreeOnly[0], kFreeOnly[1]});
  std::string deck = channel_deck(
      8 * kH, "[particles.init]\nmode = \"random\"\nsolid_fraction = 0.1\n", {}, modulus);
  deck.replace(deck.find("steps = 1\n"), 10, "");  // the run's length: simulation.end_time
  Run r = make(deck, set);
  const long steps = r.s.steps;
  AggregateStats a0;
  for (long k = 0; k < steps; ++k) r.s.step();
  AggregateStats a = a0;
  a.rejects = r.solver().multirate_stats().island_rejects;
  a.island_share = r.solver().multirate_stats().island;
  a.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto lab = r.solver().aggregate_labels();
  const auto& p = r.solver().particles();
  std::map<std::int32_t, int> size;
  for (auto l : lab) ++size[l];
  for (std::size_t i = 0; i < lab.size(); ++i) {
    const int n = size[lab[i]];
    a.v[n == 1 ? 0 : n == 2 ? 1 : n <= 4 ? 2 : 3] += 1;
  }
  // wall-attached: frozen particles and every member of an aggregate holding one
  std::map<std::int32_t, bool> walled;
  for (std::size_t i = 0; i < lab.size(); ++i)
    if (p.flags[i] & dem::kFrozen) walled[lab[i]] = true;
  for (std::size_t i = 0; i < lab.size(); ++i) a.v[4] += walled.count(lab[i]) ? 1 : 0;
  return a;
}

TEST(Multirate, AggregateStatisticsWithinTheScatterOfFiveSeeds) {
  const double t_end = 0.06;
  std::vector<AggregateStats> single, multi;
  for (int seed = 1; seed <= 5; ++seed) {
    single.push_back(aggregate_run(Mode::kSingle, seed, t_end));
    multi.push_back(aggregate_run(Mode::kFree, seed, t_end));
  }
  omp_set_num_threads(2);
  const char* names[5] = {"singlets", "doublets", "3-4", ">=5", "wall-attached"};
  double wall_single = 0, wall_multi = 0, worst = 0;
  for (int c = 0; c < 5; ++c) {
    double mean = 0, var = 0;
    for (const auto& a : single) mean += a.v[c] / 5;
    for (const auto& a : single) var += (a.v[c] - mean) * (a.v[c] - mean) / 4;
    // The scatter of the five seeds (sample standard deviation), at least one particle.
    const double sd = std::max(1.0, std::sqrt(var));
    std::string row;
    for (int k = 0; k < 5; ++k) {
      const double d = std::abs(multi[k].v[c] - single[k].v[c]);
      worst = std::max(worst, d / sd);
      // Measured: equal for every seed and class (the old bound, 2 sd of the seeds, allowed
      // several particles either way where the measured difference is 0).
      EXPECT_EQ(multi[k].v[c], single[k].v[c])
          << names[c] << ", seed " << k + 1 << ": multi-rate " << multi[k].v[c] << ", single-rate "
          << single[k].v[c] << ", seed scatter " << sd;
      row += fmt::format(" {:.0f}/{:.0f}", single[k].v[c], multi[k].v[c]);
    }
    fmt::print("{:>14}: single/multi per seed{}; mean {:.1f}, seed sd {:.2f}\n", names[c], row,
               mean, sd);
  }
  ASSERT_GT(single[0].v[1] + single[0].v[2] + single[0].v[3], 10)
      << "too few aggregates formed: the test compares nothing";
  for (int k = 0; k < 5; ++k) wall_single += single[k].wall_s, wall_multi += multi[k].wall_s;
  fmt::print("wall s (5 seeds): single {:.3g}, multi-rate {:.3g}\n", wall_single, wall_multi);
  print_validation("multirate_aggregate_statistics", worst, wall_multi,
                   fmt::format("single_wall_s={:.4g} seeds=5 t_end={}", wall_single, t_end));
}

}  // namespace

namespace {

/// Welch's two-sample t statistic of one class over the seeds (each sample's standard deviation
/// floored at one particle: counts are integers, and two samples that agree exactly have none).
double welch_t(const std::vector<AggregateStats>& a, const std::vector<AggregateStats>& b, int c) {
  auto mean_sd = [&](const std::vector<AggregateStats>& s) {
    double m = 0, v = 0;
    for (const auto& x : s) m += x.v[c] / double(s.size());
    for (const auto& x : s) v += (x.v[c] - m) * (x.v[c] - m) / double(s.size() - 1);
    return std::array<double, 2>{m, std::max(1.0, std::sqrt(v))};
  };
  const auto [ma, sa] = mean_sd(a);
  const auto [mb, sb] = mean_sd(b);
  return std::abs(ma - mb) / std::sqrt(sa * sa / double(a.size()) + sb * sb / double(b.size()));
}

// Issue 16's guard of the implicit aggregates and of the automatic coupling interval: the
// defaults (free flights, islands, interval auto = 9 fluid steps) against the plain single-rate
// step with one drag refresh per fluid step, on the bench scene over 0.06 s, five seeds each,
// at the quick decks' stiffness (E*/100) and at the paper's (E* = 6.5 MPa). Per class (singlets,
// doublets, 3-4, >= 5, wall-attached) Welch's two-sample t of the two sets of seeds stays below
// 2.31 (two-sided 95 %, 8 degrees of freedom); no island member leaves its bounds; islands are
// really used.
TEST(Multirate, IslandsAndIntervalKeepTheAggregateStatistics) {
  const double t_end = 0.06;
  const char* names[5] = {"singlets", "doublets", "3-4", ">=5", "wall-attached"};
  double worst = 0, wall_ref = 0, wall_new = 0;
  for (const double E : {6.5e4, 6.5e6}) {
    std::vector<AggregateStats> ref, def;
    for (int seed = 1; seed <= 5; ++seed) {
      ref.push_back(aggregate_run(Mode::kSingle, seed, t_end, E));
      def.push_back(aggregate_run(Mode::kDefault, seed, t_end, E));
    }
    omp_set_num_threads(2);
    long rejects = 0;
    double share = 0, w_ref = 0, w_new = 0;
    for (int k = 0; k < 5; ++k) {
      rejects += def[k].rejects;
      share += def[k].island_share;
      w_ref += ref[k].wall_s, w_new += def[k].wall_s;
    }
    for (int c = 0; c < 5; ++c) {
      const double t = welch_t(ref, def, c);
      worst = std::max(worst, t);
      std::string row;
      for (int k = 0; k < 5; ++k) row += fmt::format(" {:.0f}/{:.0f}", ref[k].v[c], def[k].v[c]);
      fmt::print("E* {:.3g}: {:>14}: single/default per seed{}; Welch t {:.2f}\n", E, names[c], row,
                 t);
      EXPECT_LE(t, 2.31) << names[c] << " at E* = " << E;
    }
    EXPECT_EQ(rejects, 0) << "island members beyond their bounds at E* = " << E;
    EXPECT_GT(share, 0) << "no island step at E* = " << E << ": nothing tested";
    ASSERT_GT(ref[0].v[1] + ref[0].v[2] + ref[0].v[3], 10) << "too few aggregates at E* = " << E;
    fmt::print("E* {:.3g}: wall s (5 seeds) single-rate {:.3g}, defaults {:.3g}\n", E, w_ref,
               w_new);
    wall_ref += w_ref, wall_new += w_new;
  }
  print_validation("islands_interval_aggregate_statistics", worst, wall_new,
                   fmt::format("single_wall_s={:.4g} seeds=5 t_end={}", wall_ref, t_end));
}

}  // namespace

namespace {

/// Positions and velocities by id after the bench scene at the paper's stiffness with the
/// defaults (islands, interval auto) on `threads` threads.
std::vector<double> default_state(int threads, double t_end, double& island_share) {
  omp_set_num_threads(threads);
  std::string deck = channel_deck(
      8 * kH, "[particles.init]\nmode = \"random\"\nsolid_fraction = 0.1\n", {}, 6.5e6);
  deck.replace(deck.find("steps = 1\n"), 10, "");
  Run r = make(deck, {fmt::format("simulation.end_time={:.17g}", t_end), "simulation.seed=2"});
  r.solver().set_adaptive_team(false);
  for (long k = 0; k < r.s.steps; ++k) r.s.step();
  const auto& p = r.solver().particles();
  std::vector<double> out(6 * p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto b = 6 * static_cast<std::size_t>(p.id[i]);
    out[b] = p.x[i], out[b + 1] = p.y[i], out[b + 2] = p.z[i];
    out[b + 3] = p.vx[i], out[b + 4] = p.vy[i], out[b + 5] = p.vz[i];
  }
  const auto& m = r.solver().multirate_stats();
  island_share = m.island / (m.busy + m.free + m.island);
  return out;
}

}  // namespace

TEST(Multirate, IslandsGiveTheSameBitsOnOneAndTwoThreads) {
  double s1 = 0, s2 = 0;
  const auto a = default_state(1, 0.03, s1), b = default_state(2, 0.03, s2);
  omp_set_num_threads(2);
  ASSERT_EQ(a.size(), b.size());
  long differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];
  EXPECT_EQ(differ, 0) << "1 and 2 threads differ";
  EXPECT_GT(s1, 0.05) << "few island steps: nothing tested";
  fmt::print("islands, 1 vs 2 threads: {} values differ of {}; island share {:.3f}\n", differ,
             a.size(), s1);
}

// The analysis samples on the scene's clock when a loop step spans several fluid steps
// (coupling.interval): found by tools/island_guard.py, where it took 1/9 of the time for the
// real one and collected nothing before t = 9 × analysis.start.
TEST(Multirate, AnalysisOnTheSceneClockWithACouplingInterval) {
  for (const char* interval : {"\"1\"", "\"auto\""}) {
    std::string deck =
        channel_deck(8 * kH, "[particles.init]\nmode = \"random\"\nsolid_fraction = 0.1\n");
    deck.replace(deck.find("steps = 1\n"), 10, "");
    deck += "[analysis]\nplanes = [2.0, 4.0, 6.0]\nstart = 0.001\nevery = 1e-4\n";
    ::Run r =
        make(deck, {"simulation.end_time=0.003", fmt::format("coupling.interval={}", interval)});
    const auto dir = std::filesystem::temp_directory_path() /
                     fmt::format("lbdem_mr_analysis_{}_{}", ::getpid(), interval[1]);
    std::filesystem::create_directories(dir);
    r.s.analysis->set_output_dir(dir);
    for (long k = 0; k < r.s.steps; ++k) r.s.step();
    r.s.analysis->finish();
    std::ifstream f(dir / "aggregates.csv");
    std::string line, last;
    long rows = 0;
    std::getline(f, line);  // header
    while (std::getline(f, line))
      if (!line.empty()) last = line, ++rows;
    std::filesystem::remove_all(dir);
    const double t_last = std::stod(last.substr(0, last.find(',')));
    const double t_end = double(r.s.steps) * r.s.dt;
    // aggregates.csv: a row every 1e-4 s from t = 0 to the end (31), the last at the end
    EXPECT_NEAR(t_last, t_end, r.s.dt) << "interval " << interval;
    EXPECT_NEAR(double(rows), t_end / 1e-4 + 1, 1.0) << "interval " << interval;
  }
}
