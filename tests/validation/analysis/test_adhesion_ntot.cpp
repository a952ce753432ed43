// Issue 7, item 8: a quick high-adhesion, high-Re case shows N̄_tot rising above the
// non-adhesive one. The quick C.4 deck (inputs/paper/quick/2d_C4.toml: Re = 1.5, φ = 15000,
// E*/100, the paper's freeze walls, injection at area fraction 0.1) on a channel of length 2H
// (a quarter of the paper's: the same physics per unit length, four times cheaper), up to
// t_2D = 15, against the same deck with γ = 0 (particles and walls). Both fill alike (the same
// injection); from t_2D ≈ 12 the adhesive run deposits on the walls and holds aggregates back,
// so its particle count rises while the reference stays at its steady value.
//
// Tolerance: over the window t_2D ∈ [11.7, 15] the reference's count fluctuates by ≈ 2 % (its
// standard deviation over the window; printed), so a 10 % excess is more than four of them: the
// test asserts N̄_adhesive / N̄_reference ≥ 1.10 there, and that the reference stays within 5 %
// of its own mean over the earlier window [6, 9] (steady, as for the full-length reference).
#include <gtest/gtest.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "../validation_line.hpp"
#include "lbdem/dem/particle_module.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/simulation.hpp"

using namespace lbdem;

namespace {

struct Count {
  double early = 0, late = 0, late_sd = 0, wall_s = 0;
};

Count run(bool adhesive) {
  omp_set_num_threads(1);
  std::vector<std::string> set = {"geometry.length=0.0005", "analysis.planes=[1.0]",
                                  "analysis.fluid_profile_at=1.0", "output.vtk=false"};
  if (!adhesive)
    set.insert(set.end(), {"particles.surface_energy=0", "particles.walls.surface_energy=0"});
  const auto deck = scene::Deck::from_file(
      std::filesystem::path(LBDEM_SOURCE_DIR) / "inputs/paper/quick/2d_C4.toml",
      scene::full_schema(), set);
  const auto t0 = std::chrono::steady_clock::now();
  scene::Scene s = scene::build_scene(deck);
  s.initialize();
  auto& pm = dynamic_cast<dem::ParticleModule&>(*s.particles);
  const double t_unit = 2.5e-4 / 5.8333e-3;  // H/U: t_2D = 1
  std::vector<double> early, late;
  while (pm.solver().time() < 15 * t_unit) {
    s.step();
    const double t2d = pm.solver().time() / t_unit;
    const auto n = static_cast<double>(pm.solver().particles().size());
    if (t2d >= 6 && t2d <= 9) early.push_back(n);
    if (t2d >= 11.7) late.push_back(n);
  }
  Count c;
  c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (double v : early) c.early += v / static_cast<double>(early.size());
  for (double v : late) c.late += v / static_cast<double>(late.size());
  for (double v : late) c.late_sd += (v - c.late) * (v - c.late) / static_cast<double>(late.size());
  c.late_sd = std::sqrt(c.late_sd);
  return c;
}

TEST(PaperQuick, HighAdhesionHighReNtotRisesAboveTheNonAdhesiveOne) {
  const Count ref = run(false), adh = run(true);
  omp_set_num_threads(2);
  ASSERT_GT(ref.early, 100) << "the channel did not fill: nothing compared";
  const double ratio = adh.late / ref.late;
  fmt::print(
      "N_tot over t_2D in [11.7, 15]: adhesive {:.1f}, non-adhesive {:.1f} (sd {:.2f}); ratio "
      "{:.3f}; non-adhesive over [6, 9]: {:.1f}; wall s {:.3g} + {:.3g}\n",
      adh.late, ref.late, ref.late_sd, ratio, ref.early, adh.wall_s, ref.wall_s);
  EXPECT_GE(ratio, 1.10);
  EXPECT_NEAR(ref.late / ref.early, 1.0, 0.05) << "the non-adhesive reference is not steady";
  lbdem::test::print_validation("paper_quick_c4_ntot_excess", ratio - 1, adh.wall_s + ref.wall_s,
                                fmt::format("adhesive={:.1f} reference={:.1f} reference_sd={:.2f}",
                                            adh.late, ref.late, ref.late_sd));
}

}  // namespace
