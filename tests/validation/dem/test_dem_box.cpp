// Many-particle DEM validation: stiff cases at the automatic step, thread determinism, bad input.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "dem_deck_runner.hpp"
#include "lbdem/core/error.hpp"

using namespace lbdem;
using lbdem::test::print_validation;

namespace {

/// 1000 adhesive spheres in a closed box (inputs/dem_box_agglomeration.toml), 1e5 steps at the
/// automatic step; watchdog every 1000 steps; kinetic energy may never exceed its start value by
/// more than the adhesive energy that contacts can release (bounded here by 2× the start).
void stiff_case(const std::string& modulus, const std::string& label) {
  const auto deck =
      scene::Deck::from_file(test::input_path("dem_box_agglomeration.toml"), scene::full_schema(),
                             {"particles.effective_modulus=" + modulus, "output.vtk=false"});
  auto mod = dem::make_module(deck, scene::geometry_from_deck(deck));
  auto& pm = dynamic_cast<dem::ParticleModule&>(*mod);
  const auto t0 = std::chrono::steady_clock::now();
  mod->initialize();
  const auto& s = pm.solver();
  const double ke0 = s.stats().kinetic_energy;
  const std::size_t n0 = s.particles().size();
  ASSERT_EQ(n0, 1000u);
  double ke_max = ke0;
  const long steps = 100000;
  for (long k = 1; k <= steps; ++k) {
    mod->step();
    if (k % 1000 == 0) {
      mod->check_health(k);
      ke_max = std::max(ke_max, s.stats().kinetic_energy);
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto st = s.stats();
  // Every particle still inside the box.
  const auto& p = s.particles();
  const auto& c = pm.config();
  long outside = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] < c.lo[0] || p.x[i] > c.hi[0] || p.y[i] < c.lo[1] || p.y[i] > c.hi[1] ||
        p.z[i] < c.lo[2] || p.z[i] > c.hi[2])
      ++outside;
  print_validation(
      label, ke_max / ke0 - 1, wall,
      fmt::format("dt_s={:.4g} steps={} ke_end_over_ke0={:.4g} contacts={} "
                  "particle_steps_per_s={:.4g}",
                  s.dt(), steps, st.kinetic_energy / ke0, st.contacts, 1000.0 * steps / wall));
  EXPECT_EQ(p.size(), n0);
  EXPECT_EQ(s.removed(), 0);
  EXPECT_EQ(outside, 0);
  EXPECT_LT(ke_max, 2 * ke0);
  EXPECT_LT(st.kinetic_energy, ke0);  // damping + adhesion dissipate
  EXPECT_GT(st.contacts, 0);
}

}  // namespace

TEST(DemStiff, SoftModulus6p5MPa) {
  stiff_case("6.5e6", "dem_stiff_box_E6.5MPa");
}
TEST(DemStiff, StiffModulus1GPa) {
  stiff_case("1e9", "dem_stiff_box_E1GPa");
}

TEST(DemDeterminism, OneVsTwoThreadsBitwise) {
  // Adhesive, frictional, rolling + twisting, walls: every slot active; 16³ = 4096 particles
  // so that every loop runs in parallel (kParallelMin).
  const std::vector<std::string> ov = {"particles.contact.rolling=\"dominik_tielens\"",
                                       "particles.contact.twisting=\"marshall\"",
                                       "particles.init.velocity_rms=0.05",
                                       "output.vtk=false",
                                       "geometry.length=1.92e-4",
                                       "geometry.height=1.92e-4",
                                       "geometry.width=1.92e-4",
                                       "geometry.cells_across=16"};
  setenv("LBDEM_DEM_TEAM", "all", 1);  // the full team on every step (no adaptive switch)
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    auto r = test::run_deck("dem_box_agglomeration.toml", ov, 1500);
    const auto& p = r.particles().solver().particles();
    std::vector<std::array<double, 9>> st(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      st[static_cast<std::size_t>(p.id[i])] = {p.x[i],  p.y[i],  p.z[i],  p.vx[i], p.vy[i],
                                               p.vz[i], p.wx[i], p.wy[i], p.wz[i]};
    return std::make_pair(st, r.wall_s);
  };
  const auto a = run(1);
  const auto b = run(2);
  omp_set_num_threads(2);
  ASSERT_EQ(a.first.size(), b.first.size());
  ASSERT_EQ(a.first.size(), 4096u);
  long differ = 0;
  for (std::size_t i = 0; i < a.first.size(); ++i)
    if (std::memcmp(a.first[i].data(), b.first[i].data(), sizeof(a.first[i])) != 0) ++differ;
  print_validation("dem_thread_determinism", static_cast<double>(differ), a.second + b.second,
                   fmt::format("particles={} wall_1thread_s={:.3g} wall_2threads_s={:.3g}",
                               a.first.size(), a.second, b.second));
  EXPECT_EQ(differ, 0);
}

TEST(DemDeterminism, BenchSystemOneVsTwoThreadsBitwise) {
  // The periodic bench system (monodisperse fast path, no walls), 16³ particles at 0.3.
  setenv("LBDEM_DEM_TEAM", "all", 1);  // the full team on every step (no adaptive switch)
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    const auto deck =
        scene::Deck::from_string(dem::bench_deck(16, 0.3, 600, 1), scene::full_schema());
    auto mod = dem::make_module(deck, scene::geometry_from_deck(deck));
    const auto t0 = std::chrono::steady_clock::now();
    mod->initialize();
    for (int k = 0; k < 600; ++k) mod->step();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& p = dynamic_cast<dem::ParticleModule&>(*mod).solver().particles();
    std::vector<std::array<double, 9>> st(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      st[static_cast<std::size_t>(p.id[i])] = {p.x[i],  p.y[i],  p.z[i],  p.vx[i], p.vy[i],
                                               p.vz[i], p.wx[i], p.wy[i], p.wz[i]};
    return std::make_pair(st, wall);
  };
  const auto a = run(1);
  const auto b = run(2);
  omp_set_num_threads(2);
  ASSERT_EQ(a.first.size(), 4096u);
  long differ = 0;
  for (std::size_t i = 0; i < a.first.size(); ++i)
    if (std::memcmp(a.first[i].data(), b.first[i].data(), sizeof(a.first[i])) != 0) ++differ;
  print_validation("dem_thread_determinism_bench_system", static_cast<double>(differ),
                   a.second + b.second);
  EXPECT_EQ(differ, 0);
}

namespace {
std::string deck_error_key(const std::string& file, const std::vector<std::string>& ov) {
  try {
    const auto deck = scene::Deck::from_file(test::input_path(file), scene::full_schema(), ov);
    auto m = dem::make_module(deck, scene::geometry_from_deck(deck));
    m->initialize();
  } catch (const DeckError& e) {
    fmt::print("DeckError: {}\n", e.what());
    return e.key();
  }
  return "";
}
}  // namespace

TEST(DemBadInput, ClearErrors) {
  const auto t0 = std::chrono::steady_clock::now();
  // Overlapping initial particles.
  EXPECT_EQ(deck_error_key("dem_hertz_collision.toml",
                           {"particles.init.positions=[4.5e-5,5e-5,5e-5,5.2e-5,5e-5,5e-5]"}),
            "particles.init.positions");
  // A particle outside the domain.
  EXPECT_EQ(deck_error_key("dem_hertz_collision.toml",
                           {"particles.init.positions=[4.5e-5,5e-5,5e-5,2.5e-4,5e-5,5e-5]"}),
            "particles.init.positions");
  // Negative radius, negative modulus, negative density.
  EXPECT_EQ(deck_error_key("dem_hertz_collision.toml", {"particles.init.radii=[5e-6,-5e-6]"}),
            "particles.init.radii");
  EXPECT_EQ(deck_error_key("dem_hertz_collision.toml", {"particles.effective_modulus=-6.5e6"}),
            "particles.effective_modulus");
  EXPECT_EQ(deck_error_key("dem_box_agglomeration.toml",
                           {"particles.youngs_modulus=-1e7", "particles.effective_modulus=1e7"}),
            "particles.youngs_modulus");
  EXPECT_EQ(deck_error_key("dem_hertz_collision.toml", {"particles.diameter=-1e-5"}),
            "particles.diameter");
  // JKR without surface energy; rolling without JKR; wrong list length.
  EXPECT_EQ(deck_error_key("dem_hertz_collision.toml", {"particles.contact.normal=\"jkr\""}),
            "particles.contact.normal");
  EXPECT_EQ(deck_error_key("dem_hertz_collision.toml", {"particles.init.velocities=[0.1,0.0]"}),
            "particles.init.velocities");
  // A step above the stability bound is refused (RefusedError at initialize, reported by check).
  {
    const auto deck = scene::Deck::from_file(test::input_path("dem_hertz_collision.toml"),
                                             scene::full_schema(), {"particles.time_step.dt=1e-6"});
    auto m = dem::make_module(deck, scene::geometry_from_deck(deck));
    Report rep;
    m->report(rep);
    EXPECT_TRUE(rep.refused());
    EXPECT_THROW(m->initialize(), RefusedError);
    const auto deck2 = scene::Deck::from_file(
        test::input_path("dem_hertz_collision.toml"), scene::full_schema(),
        {"particles.time_step.dt=1e-6", "particles.time_step.allow_unsafe=true"});
    auto m2 = dem::make_module(deck2, scene::geometry_from_deck(deck2));
    Report rep2;
    m2->report(rep2);
    EXPECT_FALSE(rep2.refused());
    EXPECT_FALSE(rep2.diagnostics.empty());
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  print_validation("dem_bad_input", HasFailure() ? 1.0 : 0.0, wall);
}
