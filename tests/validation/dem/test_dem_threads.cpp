// Thread-count independence of the DEM step for small systems (issue 8): DemSolver::step() runs
// one team per step from kStepParallelMin particles, so systems of a few hundred particles now
// run on every thread. physics.md §4.9 asks for the same bits for any thread count: each case
// runs 1 and 2 threads from the same deck and compares every particle's x, v, ω bit for bit,
// plus the contact counts, after a few hundred steps with adhesive contacts and walls. A last
// test lets the adaptive team switch between one thread and two during the run: same bits.
#include <gtest/gtest.h>
#include <omp.h>

#include <array>
#include <cstring>
#include <string>
#include <vector>

#include "dem_deck_runner.hpp"

using namespace lbdem;
using lbdem::test::print_validation;

namespace {

struct Snapshot {
  std::vector<std::array<double, 9>> state;  ///< by particle id
  dem::DemStats stats;
  long rebuilds = 0;
  int team = 0;  ///< threads of the last step's team
  double wall_s = 0;
};

Snapshot run(const scene::Deck& deck, int threads, long steps) {
  omp_set_num_threads(threads);
  auto mod = dem::make_module(deck, scene::geometry_from_deck(deck));
  auto& pm = dynamic_cast<dem::ParticleModule&>(*mod);
  const auto t0 = std::chrono::steady_clock::now();
  mod->initialize();
  pm.solver().set_adaptive_team(false);  // the full team on every step, loaded machine or not
  for (long k = 0; k < steps; ++k) mod->step();
  Snapshot s;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& p = pm.solver().particles();
  s.state.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    s.state.at(static_cast<std::size_t>(p.id[i])) = {p.x[i],  p.y[i],  p.z[i],  p.vx[i], p.vy[i],
                                                     p.vz[i], p.wx[i], p.wy[i], p.wz[i]};
  s.stats = pm.solver().stats();
  s.rebuilds = pm.solver().rebuilds();
  s.team = pm.solver().phase_times().team;
  return s;
}

/// Runs the deck with 1 and 2 threads and expects identical bits; returns the 1-thread run.
Snapshot expect_same_bits(const scene::Deck& deck, long steps, const std::string& label) {
  const Snapshot a = run(deck, 1, steps);
  const Snapshot b = run(deck, 2, steps);
  omp_set_num_threads(2);
  EXPECT_EQ(a.team, 1);
  EXPECT_EQ(b.team, 2) << "the 2-thread run did not open a team of 2: the test compares nothing";
  EXPECT_GE(a.state.size(), dem::kStepParallelMin);
  EXPECT_EQ(a.state.size(), b.state.size());
  long differ = 0;
  for (std::size_t i = 0; i < a.state.size() && i < b.state.size(); ++i)
    if (std::memcmp(a.state[i].data(), b.state[i].data(), sizeof(a.state[i])) != 0) ++differ;
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(a.stats.contacts, b.stats.contacts);
  EXPECT_EQ(a.stats.wall_contacts, b.stats.wall_contacts);
  EXPECT_EQ(a.stats.frozen, b.stats.frozen);
  EXPECT_EQ(a.rebuilds, b.rebuilds);
  print_validation(label, static_cast<double>(differ), a.wall_s + b.wall_s,
                   fmt::format("particles={} steps={} contacts={} wall_contacts={} frozen={} "
                               "rebuilds={} wall_1thread_s={:.3g} wall_2threads_s={:.3g}",
                               a.state.size(), steps, a.stats.contacts, a.stats.wall_contacts,
                               a.stats.frozen, a.rebuilds, a.wall_s, b.wall_s));
  return a;
}

std::vector<std::string> box512(std::vector<std::string> extra) {
  // inputs/dem_box_agglomeration.toml shrunk to 8 × 8 × 8 = 512 particles (spacing 1.2 d, walls
  // 1 µm away from the outer layer) and shaken at 0.2 m/s rms: within 600 steps at the automatic
  // step (≈ 4.5e-8 s) particles travel ≈ 5 µm, so pairs and walls come into JKR contact.
  std::vector<std::string> ov = {"geometry.length=9.6e-5",          "geometry.height=9.6e-5",
                                 "geometry.width=9.6e-5",           "geometry.cells_across=8",
                                 "particles.init.velocity_rms=0.2", "output.vtk=false"};
  ov.insert(ov.end(), extra.begin(), extra.end());
  return ov;
}

}  // namespace

TEST(DemThreads, Box512JkrWallsOneVsTwoThreadsBitwise) {
  // Monodisperse fast path: JKR + Mindlin + Tsuji between particles and against six walls.
  const auto deck = scene::Deck::from_file(test::input_path("dem_box_agglomeration.toml"),
                                           scene::full_schema(), box512({}));
  const Snapshot a = expect_same_bits(deck, 600, "dem_threads_box512");
  EXPECT_EQ(a.state.size(), 512u);
  EXPECT_GT(a.stats.contacts, 20);  // the sweeps did contact work
  EXPECT_GT(a.stats.wall_contacts, 5);
  EXPECT_GT(a.rebuilds, 2);  // steps with and without a rebuild (both paths of step())
}

TEST(DemThreads, Box512PolydisperseRollingTwistingOneVsTwoThreadsBitwise) {
  // Per-pair constants (polydisperse) with every slot on: rolling and twisting resistance.
  const auto deck = scene::Deck::from_file(
      test::input_path("dem_box_agglomeration.toml"), scene::full_schema(),
      box512({"particles.polydispersity=0.15", "particles.contact.rolling=\"dominik_tielens\"",
              "particles.contact.twisting=\"marshall\""}));
  const Snapshot a = expect_same_bits(deck, 600, "dem_threads_box512_poly");
  EXPECT_GT(a.stats.contacts, 20);
  EXPECT_GT(a.stats.wall_contacts, 5);
}

TEST(DemThreads, Channel2dFreezeWallsOneVsTwoThreadsBitwise) {
  // The paper's 2D channel particles (d = 10 µm, E* = 6.5 MPa, γ for φ = 15000), periodic in x,
  // freeze walls, random fill at area fraction 0.1 (≈ 640 particles), shaken at 0.2 m/s rms:
  // particles freeze on the walls during the run, which requests rebuilds inside the sweep.
  const std::string text = R"(
[simulation]
dimension = 2
steps = 800
seed = 3
[geometry]
shape = "channel"
length = 2.0e-3
height = 2.5e-4
periodic = ["x"]
cells_across = 50
[output]
vtk = false
[particles]
diameter = 1.0e-5
density = 2600.0
effective_modulus = 6.5e6
surface_energy = 8.29446e-4
restitution = 0.5
[particles.contact]
tangential = "none"
[particles.walls]
adhesion = true
freeze = true
[particles.init]
mode = "random"
solid_fraction = 0.1
velocity_rms = 0.2
)";
  const auto deck = scene::Deck::from_string(text, scene::full_schema(), {}, "channel2d_threads");
  const Snapshot a = expect_same_bits(deck, 800, "dem_threads_channel2d");
  EXPECT_GT(a.state.size(), 600u);
  EXPECT_LT(a.state.size(), 680u);
  EXPECT_GT(a.stats.frozen, 0);  // the freeze path ran
  EXPECT_GT(a.stats.contacts, 0);
}

TEST(DemThreads, AdaptiveTeamGivesTheSameBits) {
  // The adaptive team (the default) runs windows of 64 steps with 2 threads and with 1 and
  // switches between them; 600 steps hold several windows of each. Same bits as 1 thread.
  const auto deck = scene::Deck::from_file(test::input_path("dem_box_agglomeration.toml"),
                                           scene::full_schema(), box512({}));
  const Snapshot a = run(deck, 1, 600);
  omp_set_num_threads(2);
  const auto t0 = std::chrono::steady_clock::now();
  auto mod = dem::make_module(deck, scene::geometry_from_deck(deck));
  auto& pm = dynamic_cast<dem::ParticleModule&>(*mod);
  mod->initialize();
  int teams_seen = 0;  // bit 0: a step with 1 thread, bit 1: a step with 2
  for (int k = 0; k < 600; ++k) {
    mod->step();
    teams_seen |= pm.solver().phase_times().team == 1 ? 1 : 2;
  }
  EXPECT_EQ(teams_seen, 3) << "the adaptive team did not try both sizes";
  const auto& p = pm.solver().particles();
  long differ = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::array<double, 9> v = {p.x[i],  p.y[i],  p.z[i],  p.vx[i], p.vy[i],
                                     p.vz[i], p.wx[i], p.wy[i], p.wz[i]};
    if (std::memcmp(v.data(), a.state.at(static_cast<std::size_t>(p.id[i])).data(), sizeof(v)) != 0)
      ++differ;
  }
  EXPECT_EQ(differ, 0);
  print_validation(
      "dem_threads_adaptive_team", static_cast<double>(differ),
      a.wall_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
      fmt::format("particles={} steps=600 teams_seen={} wall_1thread_s={:.3g}", p.size(),
                  teams_seen, a.wall_s));
}
