// `lbdem bench analysis`: the cost of one analysis step per particle (sort by id when the slots
// changed, union-find over the active contacts, crossings, profile) on the DEM bench system
// (`lbdem bench dem`: a periodic box of adhesive JKR spheres that aggregate), so the number
// says how often a production run can afford the analysis. The particles are stepped between
// analysis steps as in a run (a neighbour rebuild reorders the slots now and then).
#include <fmt/format.h>
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "lbdem/analysis/analysis_module.hpp"
#include "lbdem/dem/dem_module.hpp"
#include "lbdem/dem/particle_module.hpp"
#include "lbdem/scene/common_keys.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/geometry.hpp"

namespace lbdem::analysis {

int run_bench(const BenchOptions& o) {
  scene::Schema schema;
  scene::declare_common_keys(schema);
  dem::declare_keys(schema);
  declare_keys(schema);
  const std::vector<int> sizes = o.quick ? std::vector<int>{8} : std::vector<int>{22, 46};
  if (!o.json)
    fmt::print("{:>8} {:>9} {:>7} {:>9} {:>10} {:>11} {:>13} {:>15}\n", "N", "fraction", "threads",
               "samples", "contacts", "aggregates", "ns/particle", "DEM ns/p-step");
  for (int n : sizes)
    for (double phi : {0.05, 0.3})
      for (int th : o.threads) {
        omp_set_num_threads(th);
        const long N = static_cast<long>(n) * n * n;
        const long samples = o.quick ? 20 : std::max(20L, 2000000L / N);
        const long between = 10;  // particle steps between two analysis steps
        const std::string text = dem::bench_deck(n, phi, 1, 1) +
                                 "[analysis]\nplanes = [0.25, 0.5, 0.75]\nfluid_profile_at = 0.5\n";
        const auto deck = scene::Deck::from_string(text, schema, {}, "bench_analysis");
        const scene::Geometry geom = scene::geometry_from_deck(deck);
        auto pm = dem::make_module(deck, geom);
        auto an = make_module(deck, geom);
        an->connect({pm.get(), an.get()});
        pm->initialize();
        an->initialize();
        for (long k = 0; k < 200; ++k) pm->step();  // let contacts form
        double wall = 0, wall_dem = 0;
        for (long s = 0; s < samples; ++s) {
          const auto d0 = std::chrono::steady_clock::now();
          for (long k = 0; k < between; ++k) pm->step();
          const auto t0 = std::chrono::steady_clock::now();
          wall_dem += std::chrono::duration<double>(t0 - d0).count();
          an->step();
          wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }
        scene::NamedValues ser;
        an->series(ser);
        double agg = 0;
        for (const auto& [k, v] : ser)
          if (k == "analysis_aggregates") agg = v;
        const auto st = dynamic_cast<dem::ParticleModule&>(*pm).solver().stats();
        const double ns = 1e9 * wall / (double(N) * double(samples));
        const double ns_dem = 1e9 * wall_dem / (double(N) * double(samples * between));
        if (o.json)
          fmt::print(
              "{{\"bench\": \"analysis\", \"n\": {}, \"fraction\": {}, \"threads\": {}, "
              "\"samples\": {}, \"wall_s\": {:.6g}, \"ns_per_particle\": {:.6g}, "
              "\"dem_ns_per_particle_step\": {:.6g}, \"contacts\": {}, \"aggregates\": {}}}\n",
              N, phi, th, samples, wall, ns, ns_dem, st.contacts, agg);
        else
          fmt::print("{:>8} {:>9} {:>7} {:>9} {:>10} {:>11} {:>13.4g} {:>15.4g}\n", N, phi, th,
                     samples, st.contacts, agg, ns, ns_dem);
        std::fflush(stdout);
      }
  return 0;
}

}  // namespace lbdem::analysis
