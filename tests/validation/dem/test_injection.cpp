// Non-adhesive injection holds the target solid fraction (physics.md §1.4, §4.6): a 2D channel
// with an inlet and an outlet, the analytic Poiseuille field (one-way, fluid_field = "analytic"),
// Hertz contacts, particles injected at the mean-flux rate f = φ U H/(π d²/4) with flux-weighted
// cross-stream positions and removed when they pass x = L. After the filling, the time-averaged
// count over the channel downstream of the insertion slab is compared with φ A/(π d²/4).
//
// Scaled case (what matters here is geometric): d/H (the wall exclusion: centres stay r from the
// walls, so the flux rule fills H − d, not H, and the count is low by ≈ d/H: 1 % at H = 100 d,
// 3.8 % at the paper's H = 25 d), the counted length (L − slab − r)/d, φ, and the number injected
// during the averaging window (the statistical error). Dynamical groups only need to stay small:
// the Stokes number τ_p U/H = 0.002 (particles keep their streamline between collisions), the
// collision overlap δ/r (a few %, soft particles at E* = 2.5 kPa), and U Δt_loop/slab = 0.04
// (the slab clears between injections). So: U = 0.1 m/s (34 × the paper's), L = 20 d,
// H = 100 d, E* = 2.5 kPa; the rest as the paper (d = 10 µm, ρ_p = 2600, water).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>

#include "../validation_line.hpp"
#include "lbdem/dem/particle_module.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/simulation.hpp"

namespace lbdem {
namespace {

constexpr double kD = 10e-6, kH = 100 * kD, kL = 20 * kD, kU = 0.1, kPhi = 0.1;

std::string deck_text() {
  return fmt::format(R"(
[simulation]
dimension = 2
steps = 1
seed = 2024
[geometry]
shape = "channel"
length = {L:.17g}
height = {H:.17g}
cells_across = 100
[fluid]
density = 1000.0
viscosity = 1.0e-3
collision = "trt"
tau = 0.575                   # fluid step 2.5 µs: one DEM step per loop step
initial = "developed"
[fluid.inlet]
velocity = {U:.17g}
[fluid.outlet]
pressure = 0.0
[coupling]
mode = "one_way"
fluid_field = "analytic"
[particles]
diameter = {d:.17g}
density = 2600.0
effective_modulus = 2.5e3     # soft: collision overlaps of a few % at the shear of this flow
surface_energy = 0.0          # non-adhesive: Hertz contacts and walls
[particles.neighbor]
skin = {d:.17g}
[particles.inject]
solid_fraction = {phi}
)",
                     fmt::arg("L", kL), fmt::arg("H", kH), fmt::arg("U", kU), fmt::arg("d", kD),
                     fmt::arg("phi", kPhi));
}

TEST(Injection, NonAdhesiveHoldsTheSolidFraction) {
  const auto t0 = std::chrono::steady_clock::now();
  const scene::Deck deck =
      scene::Deck::from_string(deck_text(), scene::full_schema(), {}, "<test>");
  scene::Scene sc = scene::build_scene(deck);
  sc.initialize();
  auto& pm = dynamic_cast<dem::ParticleModule&>(*sc.particles);
  const dem::Injector& in = *pm.injector();
  ASSERT_EQ(sc.n_sub, 1);

  // Counted region: downstream of the insertion slab, x in [x_a, L].
  const double r = 0.5 * kD, x_a = r + in.spec().slab;
  const double f = kPhi * kU * kH / (kPi * kD * kD / 4);  // mean-flux rate, physics.md §1.4
  const double target = kPhi * (kL - x_a) * kH / (kPi * kD * kD / 4);
  // Flux balance (centres ≥ r from the walls): centres per area f/Q_c over the band H − 2r.
  // Residence τ(y) = (L − x_a)/u(y): the M/G/∞ count has Var(time mean over T) = f E[τ²]/T,
  // E[τ²] = (L − x_a)² ∫dy/u / Q_c under flux weighting.
  const int m = 100000;
  double Qc = 0, inv_u = 0;
  for (int j = 0; j < m; ++j) {
    const double y = r + (j + 0.5) * (kH - 2 * r) / m;
    const double u = 6 * kU * y * (kH - y) / (kH * kH);
    Qc += u * (kH - 2 * r) / m;
    inv_u += (kH - 2 * r) / m / u;
  }
  const double predicted = f * (kL - x_a) * (kH - 2 * r) / Qc;
  const double tau_mean = (kL - x_a) / kU;  // flow-through time of the counted region

  // Filling: the slowest (near-wall, u ≈ 0.03 U) particles take 33 flow-throughs; after 15 the
  // missing share is 0.3 % of the count (flux-weighted residence tail, derived in the report).
  const long fill = std::lround(15 * tau_mean / sc.dt);
  // Window: 16 000 injected (the standard error of the mean count is then ≈ 1 %).
  const long window = std::lround(16000 / f / sc.dt);
  for (long k = 0; k < fill; ++k) sc.step();
  double sum = 0;
  long samples = 0;
  for (long k = 0; k < window; ++k) {
    sc.step();
    if (k % 100 == 0)
      for (scene::Module* mo : sc.all()) mo->check_health(k);
    const dem::ParticleStore& p = pm.solver().particles();
    long n = 0;
    for (std::size_t i = 0; i < p.size(); ++i) n += p.x[i] >= x_a && p.x[i] <= kL;
    sum += double(n);
    ++samples;
  }
  const double mean = sum / double(samples);
  const double T = double(window) * sc.dt;
  const double E_tau2 = (kL - x_a) * (kL - x_a) * inv_u / Qc;
  const double sigma = std::sqrt(f * E_tau2 / T);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const dem::DemSolver& s = pm.solver();
  const double err = mean / target - 1;
  fmt::print(
      "injection: rate {:.6g} 1/s (formula {:.6g}), injected {}, removed {}, in domain {}, "
      "delays {}, mean count {:.2f} over {:.3g} s ({} samples), target φA/(πd²/4) = {:.2f}, "
      "flux balance {:.2f} ± {:.2f}, max overlap {:.3g} r\n",
      in.rate(), f, in.injected(), s.removed(), s.particles().size(), in.delays(), mean, T, samples,
      target, predicted, sigma, s.max_overlap_ratio());
  lbdem::test::print_validation(
      "injection_solid_fraction_2d", std::abs(err), wall_s,
      fmt::format("mean={:.2f} target={:.2f} predicted={:.2f} sigma={:.2f}", mean, target,
                  predicted, sigma));

  EXPECT_NEAR(in.rate() / f, 1.0, 1e-4);
  // the solid fraction within 5 % of the target (what the users asked for)
  EXPECT_LT(std::abs(err), 0.05);
  // and the flux-balance prediction (wall exclusion included) within 4 standard errors
  EXPECT_NEAR(mean, predicted, 4 * sigma);
  // every particle accounted for: injected = removed + still in the domain
  EXPECT_EQ(in.injected(), s.removed() + static_cast<long>(s.particles().size()));
  EXPECT_LT(s.max_overlap_ratio(), 0.2);
}

}  // namespace
}  // namespace lbdem
