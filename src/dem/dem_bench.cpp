// `lbdem bench dem`: the LAMMPS throughput system of ../shared/bench/lammps/in.bench_jkr
// (periodic box, simple-cubic start, JKR + Mindlin + Tsuji, d = 10 µm, dt = 4e-8 s, skin 0.1 d)
// run through a deck, so the bench exercises the production code path.
#include <fmt/format.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "lbdem/dem/dem_module.hpp"
#include "lbdem/dem/particle_module.hpp"
#include "lbdem/scene/common_keys.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/geometry.hpp"

namespace lbdem::dem {

/// The bench deck for n³ particles at solid fraction phi (also used by tools/bench_vs_lammps.sh
/// through `lbdem bench dem`).
std::string bench_deck(int n, double phi, long steps, long long seed) {
  const double d = 1e-5;
  const double a = d * std::cbrt(kPi / (6 * phi));
  const double L = n * a;
  return fmt::format(R"(
[simulation]
dimension = 3
steps = {steps}
seed = {seed}
[geometry]
shape = "box"
length = {L:.17g}
height = {L:.17g}
width = {L:.17g}
periodic = ["x", "y", "z"]
cells_across = {n}
[output]
vtk = false
[particles]
diameter = 1e-5
density = 2600.0
youngs_modulus = 6.5e6
poisson_ratio = 0.3
surface_energy = 1.6589e-4
restitution = 0.5
friction = 0.3
[particles.contact]
normal = "jkr"
tangential = "mindlin"
damping = "tsuji"
[particles.time_step]
dt = 4e-8
impact_speed = 0.5
[particles.neighbor]
skin = 1e-6
[particles.init]
mode = "lattice"
solid_fraction = {phi}
velocity_rms = 0.2
)",
                     fmt::arg("steps", steps), fmt::arg("seed", seed), fmt::arg("L", L),
                     fmt::arg("n", n), fmt::arg("phi", phi));
}

int run_bench(const BenchOptions& o) {
  // Environment overrides (used by tools/bench_vs_lammps.sh): comma-separated lists.
  auto env_list = [](const char* name, std::vector<double> fallback) {
    const char* e = std::getenv(name);
    if (!e) return fallback;
    std::vector<double> out;
    std::string t;
    for (const char* c = e;; ++c) {
      if (*c == ',' || *c == 0) {
        if (!t.empty()) out.push_back(std::stod(t));
        t.clear();
        if (*c == 0) break;
      } else {
        t += *c;
      }
    }
    return out;
  };
  std::vector<int> sizes;
  for (double v : env_list("LBDEM_BENCH_DEM_SIZES",
                           o.quick ? std::vector<double>{8} : std::vector<double>{22, 46}))
    sizes.push_back(static_cast<int>(v));
  const std::vector<double> fractions = env_list("LBDEM_BENCH_DEM_FRACTIONS", {0.05, 0.3});
  const char* st = std::getenv("LBDEM_BENCH_DEM_STEPS");
  if (!o.json)
    fmt::print("{:>8} {:>9} {:>7} {:>7} {:>9} {:>10} {:>9} {:>13}\n", "N", "fraction", "threads",
               "steps", "wall_s", "contacts", "rebuilds", "part-steps/s");
  // The particle module's own schema: a benchmark does not need (or link) the other modules.
  scene::Schema schema;
  scene::declare_common_keys(schema);
  declare_keys(schema);
  for (int n : sizes)
    for (double phi : fractions)
      for (int th : o.threads) {
        const long N = static_cast<long>(n) * n * n;
        long steps = st ? std::atol(st) : (o.quick ? 200 : std::max(200L, 20000000L / N));
        omp_set_num_threads(th);
        const auto deck =
            scene::Deck::from_string(bench_deck(n, phi, steps, 1), schema, {}, "bench_dem");
        auto mod = make_module(deck, scene::geometry_from_deck(deck));
        auto* pm = dynamic_cast<ParticleModule*>(mod.get());
        mod->initialize();
        const auto t0 = std::chrono::steady_clock::now();
        for (long k = 0; k < steps; ++k) mod->step();
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const auto s = pm->solver().stats();
        const double rate = static_cast<double>(N) * static_cast<double>(steps) / wall;
        if (o.json)
          fmt::print(
              "{{\"bench\": \"dem\", \"n\": {}, \"lattice\": {}, \"fraction\": {}, \"threads\": "
              "{}, "
              "\"steps\": {}, \"wall_s\": {:.6g}, \"particle_steps_per_s\": {:.6g}, "
              "\"contacts\": {}, \"rebuilds\": {}, \"kinetic_energy\": {:.6g}}}\n",
              N, n, phi, th, steps, wall, rate, s.contacts, pm->solver().rebuilds(),
              s.kinetic_energy);
        else
          fmt::print("{:>8} {:>9} {:>7} {:>7} {:>9.3f} {:>10} {:>9} {:>13.4g}\n", N, phi, th, steps,
                     wall, s.contacts, pm->solver().rebuilds(), rate);
        std::fflush(stdout);
      }
  return 0;
}

}  // namespace lbdem::dem
