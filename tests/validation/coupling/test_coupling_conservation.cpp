// Two-way coupling: conservation and determinism (physics.md §3.4, §4.9, §5.5–5.8, §6):
//   - fluid mass with particles crossing many cells (ε moving through the grid);
//   - bitwise thread independence of a coupled run (particles and fluid populations);
//   - density fluctuations caused by a sphere dragged through quiescent fluid, per kernel.
// (File name: tests/validation/coupling/CMakeLists.txt names each target after its file, and
// tests/validation/fluid already has a test_conservation target.)
// The grids are small: one OpenMP thread is the fastest there and does not depend on the load
// of a shared machine; the determinism case runs 1 and 2 threads on purpose.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "coupled_case.hpp"
#include "lbdem/dem/contact/kernels/jkr.hpp"
#include "lbdem/dem/neighbors/neighbor_list.hpp"
#include "lbdem/fluid/inspect.hpp"

namespace lbdem::coupling::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kD = 10e-6, kDx = 10e-6;  // particle diameter = lattice spacing (the 3D mesh)

/// 3D fully periodic box of nx × ny × ny nodes, dx = 10 µm, τ = 0.8 (dt = 10 µs, so 1 m/s is a
/// lattice speed of 1), fluid at rest, two-way coupling; particles in list mode.
std::string box_deck(int nx, int ny, const std::string& positions, const std::string& velocities,
                     const std::string& motion, const std::string& coupling) {
  return periodic_box(
      nx, ny, kDx,
      fmt::format(R"(
[fluid]
tau = 0.8
[particles]
diameter = {d:.17g}
density = 2600.0
[particles.init]
mode = "list"
positions = [{pos}]
velocities = [{vel}]
motion = [{mot}]
[coupling]
mode = "two_way"
{cpl}
)",
                  fmt::arg("d", kD), fmt::arg("pos", positions), fmt::arg("vel", velocities),
                  fmt::arg("mot", motion), fmt::arg("cpl", coupling)));
}

// ------------------------------------------------------------------ mass

TEST(CouplingConservation, FluidMassWithParticlesCrossingCells) {
  // Guo–Zhao (physics.md §3.2): ε enters the equilibrium and the forcing, the implicit drag only
  // the velocity; collision and streaming conserve Σρ exactly, so the mass is constant to
  // rounding however ε moves: |ΔM|/M ≤ 1e-12 (Σ of 6144 values ≈ 1 each: rounding ~1e-15 per
  // step, 300 steps). 6 driven spheres at 0.02–0.04 m/s (0.02–0.04 cells per step) cross 6–12
  // cells each in every direction, 6 free ones are dragged along by the flow they create.
  Threads one(1);
  std::string pos, vel, mot;
  const double v[6][3] = {{0.04, 0, 0},       {0, 0.03, 0},     {0, 0, -0.035},
                          {0.02, 0.02, 0.02}, {-0.03, 0.01, 0}, {0.025, -0.025, 0.01}};
  for (int i = 0; i < 12; ++i) {
    const double x = (2.3 + 3.9 * i) * kDx, y = (3.1 + 1.7 * (i % 7)) * kDx,
                 z = (4.6 + 2.3 * (i % 5)) * kDx;
    pos += fmt::format("{}{:.17g}, {:.17g}, {:.17g}", i ? ", " : "", x, y, z);
    const double* w = v[i % 6];
    const double s = i < 6 ? 1.0 : 0.5;  // free ones start at half speed
    vel += fmt::format("{}{:.17g}, {:.17g}, {:.17g}", i ? ", " : "", s * w[0], s * w[1], s * w[2]);
    mot += fmt::format("{}\"{}\"", i ? ", " : "", i < 6 ? "driven" : "free");
  }
  for (const char* kern : {"kernel = \"hat\"", "kernel = \"peskin4\"\nfilter_passes = 4"}) {
    auto c = Coupled::from_text(box_deck(48, 16, pos, vel, mot, kern));
    c.initialize();
    // mass() = N_fluid + Σ f̃ (populations stored as f − w): resolves a drift down to ~1e-16.
    const double m0 = c.fluid().mass();
    double drift = 0;
    for (int s = 0; s < 300; ++s) {
      c.run(1);
      drift = std::max(drift, std::abs(c.fluid().mass() - m0) / m0);
    }
    double cells = 0;  // largest distance travelled (driven ones, straight lines), in cells
    for (std::size_t i = 0; i < c.store().size(); ++i)
      if (c.store().id[i] < 6) {
        const double* w = v[c.store().id[i]];
        cells = std::max(cells, std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) *
                                    c.particles().solver().time() / kDx);
      }
    print_validation(
        fmt::format("coupling_mass_moving_eps_{}",
                    std::string(kern).find("hat") != std::string::npos ? "hat" : "peskin4_4"),
        drift, c.wall_s,
        fmt::format("steps=300 particles={} max_cells_crossed={:.3g} eps_min={:.4g}",
                    c.store().size(), cells, c.results()["coupling_eps_min"]));
    EXPECT_LE(drift, 1e-12) << kern;
    EXPECT_EQ(c.results()["coupling_clamps"], 0.0) << kern;
  }
}

// ------------------------------------------------------------------ determinism

struct Snapshot {
  std::vector<std::array<double, 6>> pv;  ///< by id: x, y, z, vx, vy, vz
  std::uint64_t fingerprint = 0;
  std::size_t n = 0, pairs = 0;
  long contacts = 0;
  double wall_s = 0;
  int dem_team = 0;  ///< threads of the DEM's last step team
  int omp_team = 0;  ///< threads a parallel region gets in this run (the fluid's loops)
};

Snapshot run_with_threads(int threads, const std::string& deck, const std::vector<std::string>& set,
                          long steps) {
  Threads t(threads);
  auto c = Coupled::from_file(deck, set);
  c.initialize();
  // The full team on every DEM step (as tests/validation/dem/test_dem_threads.cpp): the adaptive
  // team may fall back to one thread on a loaded machine, and the test would compare less.
  c.particles().solver().set_adaptive_team(false);
  c.run(steps);
  Snapshot s;
  const auto& p = c.store();
  s.n = p.size();
  s.pv.resize(s.n);
  for (std::size_t i = 0; i < s.n; ++i)
    s.pv.at(std::size_t(p.id[i])) = {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i]};
  s.fingerprint = fluid::solver_of(*c.scene.fluid)->fingerprint();
  s.pairs = c.particles().solver().pair_count();
  s.contacts =
      c.particles().solver().stats().contacts + c.particles().solver().stats().wall_contacts;
  s.wall_s = c.wall_s;
  s.dem_team = c.particles().solver().phase_times().team;
  s.omp_team = lbdem::test::openmp_team();
  return s;
}

/// pipe_twoway_3d.toml's pipe filled with adhesive chains of 4 spheres along x, each pair at
/// the JKR zero-load overlap δ0 = a0²/(3R*) = 0.49 nm (active contacts from the first step), on a
/// square grid of rows 11.5 µm apart across the section (1.5 µm gaps: more than the skin, so only
/// the chain links are listed pairs), 5 chains per 250 µm row: ~6600 particles and ~4900 contact
/// pairs, both above dem::kParallelMin, so every threaded DEM loop (particles and pairs) runs in
/// parallel.
std::vector<std::string> pipe_chains() {
  const double R = 0.125e-3, r = 0.5 * kD, row = 11.5e-6;
  const auto jkr = dem::contact::jkr_constants(0.5 * r, 6.5e6, 8.29e-6);  // the deck's E*, γ
  const double link = kD - jkr.a0 * jkr.a0 / (3 * 0.5 * r);
  std::string pos;
  long n = 0;
  for (int iz = -12; iz <= 12; ++iz)
    for (int iy = -12; iy <= 12; ++iy) {
      const double y = R + row * iy, z = R + row * iz;
      if (std::hypot(y - R, z - R) + r > R - 2e-6) continue;
      for (int m = 0; m < 5; ++m)
        for (int q = 0; q < 4; ++q) {
          const double x = 5e-6 + 50e-6 * m + link * q;
          pos += fmt::format("{}{:.9g}, {:.9g}, {:.9g}", n++ ? ", " : "", x, y, z);
        }
    }
  return {"particles.init.mode=\"list\"", "particles.init.allow_overlap=true",
          "particles.init.positions=[" + pos + "]"};
}

TEST(CouplingConservation, ThreadDeterminism) {
  // physics.md §4.9: fixed summation orders everywhere (DEM gather over the contact array, the
  // serial deposit in slot order, row-parallel filter and sweeps) → 1 and 2 threads give the
  // same bits. Compared: every particle's position and velocity by id (memcmp of the doubles)
  // and the FNV-1a fingerprint of the fluid populations. Cases:
  //  - pipe_twoway_3d.toml (two-way, Beetstra, peskin4 + 4 passes, semi-implicit, JKR, freeze
  //    wall) with the chains above: particles and pairs > kParallelMin (asserted), 2 fluid steps
  //    = 124 DEM sub-steps with active JKR contacts;
  //  - channel_oneway_2d.toml shortened to L = 0.25 mm (39 particles) with 500 develop steps and
  //    30 steps: far below kParallelMin (its 5 % fill of this channel has 159 particles at full
  //    length; 4096 discs would not fit below ~25 % area fraction there), so its DEM runs
  //    serially; its threaded parts are the fluid sweeps (develop) and the coupling's node fields.
  // Under a loaded shared machine the 2-thread run is much slower (barriers wait for a
  // descheduled thread): only 2 fluid steps of the pipe.
  struct Case {
    const char* name;
    const char* deck;
    std::vector<std::string> set;
    long steps;
    bool parallel_dem;
  };
  const std::vector<Case> cases = {
      {"pipe_twoway_3d", "pipe_twoway_3d.toml", pipe_chains(), 2, true},
      {"channel_oneway_2d",
       "channel_oneway_2d.toml",
       {"geometry.length=0.25e-3", "particles.init.region_hi=[0.25e-3, 2.5e-4]",
        "coupling.steady_max_steps=500"},
       30,
       false},
  };
  for (const Case& k : cases) {
    const Snapshot a = run_with_threads(1, k.deck, k.set, k.steps);
    const Snapshot b = run_with_threads(2, k.deck, k.set, k.steps);
    ASSERT_EQ(a.n, b.n) << k.name;
    EXPECT_EQ(b.omp_team, 2) << k.name << ": the 2-thread run had no team of 2";
    if (k.parallel_dem) {
      EXPECT_EQ(a.dem_team, 1) << k.name;
      EXPECT_EQ(b.dem_team, 2) << k.name << ": the DEM of the 2-thread run ran on one thread";
      ASSERT_GT(a.n, dem::kParallelMin) << k.name;
      ASSERT_GT(a.pairs, dem::kParallelMin) << k.name;
      ASSERT_GT(a.contacts, 0) << k.name << " n=" << a.n << " pairs=" << a.pairs;
    }
    long differ = 0;
    for (std::size_t i = 0; i < a.n; ++i)
      differ += std::memcmp(a.pv[i].data(), b.pv[i].data(), sizeof(a.pv[i])) != 0;
    print_validation(fmt::format("coupling_thread_determinism_{}", k.name), double(differ),
                     a.wall_s + b.wall_s,
                     fmt::format("particles={} pairs={} contacts={} steps={} fluid_same={} "
                                 "wall_1thread={:.3g} wall_2threads={:.3g}",
                                 a.n, a.pairs, a.contacts, k.steps,
                                 a.fingerprint == b.fingerprint ? 1 : 0, a.wall_s, b.wall_s));
    EXPECT_EQ(differ, 0) << k.name << ": particles whose state differs between 1 and 2 threads";
    EXPECT_EQ(a.fingerprint, b.fingerprint) << k.name << ": fluid populations differ";
  }
}

// ------------------------------------------------------------------ dragged sphere

TEST(CouplingConservation, DraggedSphereDensityFluctuation) {
  // A sphere (d = dx = 10 µm) driven at U = 0.02 m/s (0.02 cells per step, Re_p = 0.2) along x
  // through a quiescent periodic box of 32 × 16 × 16 nodes for 400 steps = 8 cells (two-way,
  // semi-implicit, Stokes drag; self-correction on, the 3D default). Measured per kernel:
  //  - error: max over time and nodes of |ρ/ρ̄ − 1| (ρ̄ = mean over nodes); it is reached in the
  //    first steps (impulsive start: the sphere moves at U from t = 0);
  //  - ripple: max − min of the per-step value over the last 100 steps (two cell crossings), the
  //    part that comes from crossing cells; level: the last value (the drag's pressure dipole).
  // The pulse to beat: with the cell-centre kernel ε jumps at each crossing by V_p/ΔV = π/6, so
  // Δε/ε = (V_p/ΔV)/(1 − V_p/ΔV) = 1.10. An ε-density model (ρε conserved, §3.3) turns the ε
  // deficit of the kernel actually used, (1 − ε_min)/ε_min, into a density change of the same
  // size. Our fluid is Guo–Zhao: ε enters only the momentum equation (no ∂ε/∂t mass term), so ρ
  // sees ε only through the u²/ε terms and the drag; what is left is mostly the drag's pressure
  // dipole, ~F/(4πσ²c_s²) ~ 1e-3 lattice, smaller for wider kernels. Asserted:
  //  - every kernel ≤ 0.01·Δε/ε (the PCM pulse, by a margin of 100) and ≤ 0.5·(1 − ε_min)/ε_min
  //    (half of what an ε-density model would give with the same kernel: fails if ε leaks into
  //    the mass equation);
  //  - a wider kernel does not do worse than the next narrower one, in max and in ripple, by
  //    more than 20 % (the noise of a max over sub-cell positions: the ripple of the smoothed
  //    kernels is 7–12 % of their level).
  Threads one(1);
  const double U = 0.02, phi = kPi / 6 * kD * kD * kD / (kDx * kDx * kDx);
  const double pulse = phi / (1 - phi);
  const std::string pos =
      fmt::format("{:.17g}, {:.17g}, {:.17g}", 4.2 * kDx, 8.3 * kDx, 7.85 * kDx);
  const std::string vel = fmt::format("{:.17g}, 0.0, 0.0", U);
  struct Kern {
    const char* name;
    const char* keys;
  };
  const std::vector<Kern> kernels = {
      {"hat", "kernel = \"hat\""},
      {"peskin4", "kernel = \"peskin4\""},
      {"peskin4_2", "kernel = \"peskin4\"\nfilter_passes = 2"},
      {"peskin4_8", "kernel = \"peskin4\"\nfilter_passes = 8"},
  };
  const long steps = 400;
  std::vector<double> fluct, ripples;
  for (const Kern& k : kernels) {
    auto c = Coupled::from_text(box_deck(32, 16, pos, vel, "\"driven\"", k.keys));
    c.initialize();
    std::vector<double> rho, u, series;
    for (long s = 0; s < steps; ++s) {
      c.run(1);
      c.fluid().fields(rho, u);
      double sum = 0;
      for (double r : rho) sum += r;
      const double mean = sum / double(rho.size());
      double m = 0;
      for (double r : rho) m = std::max(m, std::abs(r / mean - 1));
      series.push_back(m);
    }
    const double mx = *std::max_element(series.begin(), series.end());
    const auto late = series.end() - 100;
    const double ripple =
        *std::max_element(late, series.end()) - *std::min_element(late, series.end());
    const double cells = (c.store().x[0] - 4.2 * kDx) / kDx;
    const double eps_min = c.results()["coupling_eps_min"];
    const double eps_pulse = (1 - eps_min) / eps_min;
    fluct.push_back(mx);
    ripples.push_back(ripple);
    print_validation(
        fmt::format("coupling_dragged_sphere_density_{}", k.name), mx, c.wall_s,
        fmt::format("ripple={:.3g} level={:.3g} pcm_pulse={:.4g} ratio_to_pcm={:.3g} "
                    "eps_min={:.4g} eps_density_pulse={:.3g} cells_crossed={:.3g}",
                    ripple, series.back(), pulse, mx / pulse, eps_min, eps_pulse, cells));
    EXPECT_LE(mx, 0.01 * pulse) << k.name;
    EXPECT_LE(mx, 0.5 * eps_pulse) << k.name;
    EXPECT_GE(cells, 7.9) << "the driven sphere must cross the cells";
  }
  for (std::size_t i = 1; i < fluct.size(); ++i) {
    EXPECT_LE(fluct[i], 1.2 * fluct[i - 1])
        << kernels[i].name << " (wider) vs " << kernels[i - 1].name;
    EXPECT_LE(ripples[i], 1.2 * ripples[i - 1])
        << kernels[i].name << " (wider) vs " << kernels[i - 1].name;
  }
}

}  // namespace
}  // namespace lbdem::coupling::testing
