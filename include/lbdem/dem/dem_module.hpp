// Entry points of the particle (DEM) module (the only DEM header the scene and the CLI include).
#pragma once
#include <memory>

#include "lbdem/core/bench.hpp"
#include "lbdem/scene/module.hpp"

namespace lbdem::scene {
struct Geometry;
}

namespace lbdem::dem {

/// Declare the [particles] table and its sub-tables and their keys.
void declare_keys(scene::Schema& schema);
/// Build the particle (DEM) module from a validated deck (throws DeckError on conflicts).
std::unique_ptr<scene::Module> make_module(const scene::Deck& deck, const scene::Geometry& geom);
/// `lbdem bench dem`; returns a process exit code.
int run_bench(const BenchOptions& options);

}  // namespace lbdem::dem
