// Entry points of the fluid module (the only fluid header the scene and the CLI include).
#pragma once
#include <memory>

#include "lbdem/core/bench.hpp"
#include "lbdem/scene/module.hpp"

namespace lbdem::scene {
struct Geometry;
}

namespace lbdem::fluid {

/// Declare the [fluid] and [porosity] tables and their keys.
void declare_keys(scene::Schema& schema);
/// Build the fluid module from a validated deck (throws DeckError on conflicts).
std::unique_ptr<scene::Module> make_module(const scene::Deck& deck, const scene::Geometry& geom);
/// `lbdem bench fluid`; returns a process exit code.
int run_bench(const BenchOptions& options);

}  // namespace lbdem::fluid
