// Entry points of the analysis module (the only analysis header the scene includes): N_tot,
// aggregates, plane crossings, velocity profiles and the pressure drop, measured inside the time
// loop after the fluid step (physics.md §7; what each CSV holds: docs/analysis.md).
#pragma once
#include <memory>

#include "lbdem/core/bench.hpp"
#include "lbdem/scene/module.hpp"

namespace lbdem::scene {
struct Geometry;
}

namespace lbdem::analysis {

/// Declare the [analysis] table and its keys.
void declare_keys(scene::Schema& schema);
/// Build the analysis module from a validated deck (it finds the particles and, when there is
/// one, the fluid in connect()).
std::unique_ptr<scene::Module> make_module(const scene::Deck& deck, const scene::Geometry& geom);
/// `lbdem bench analysis`: wall time of one analysis step per particle, on an adhesive periodic
/// box of aggregating particles; returns a process exit code.
int run_bench(const BenchOptions& options);

}  // namespace lbdem::analysis
