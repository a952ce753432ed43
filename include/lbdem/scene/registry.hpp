// The modules compiled into this lbdem, listed in one place (src/scene/modules.cpp): the schema
// and the scene builder iterate over this list and include no module header themselves.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "lbdem/core/bench.hpp"
#include "lbdem/scene/module.hpp"

namespace lbdem::scene {

struct Geometry;

struct ModuleEntry {
  std::string table;                ///< the deck table that switches the module on
  std::vector<std::string> tables;  ///< every table it declares (refused when not compiled)
  bool compiled = false;
  std::string build_option;  ///< CMake options that build it, for the refusal message
  void (*declare_keys)(Schema&) = nullptr;
  std::unique_ptr<Module> (*make)(const Deck&, const Geometry&) = nullptr;
  std::string bench_name;                       ///< `lbdem bench NAME`
  int (*bench)(const BenchOptions&) = nullptr;  ///< its benchmark
};

/// `lbdem bench coupled` (scene/coupled_bench.cpp): a composed two-way scene.
int run_coupled_bench(const BenchOptions& options);

/// `lbdem bench channel` (scene/channel_bench.cpp): time to solution of the paper's 2D channel
/// and 3D pipe through the production loop.
int run_channel_bench(const BenchOptions& options);

/// The deck of one of that bench's scenes ("channel2d" or "pipe3d") for `steps` loop steps
/// (TOML text; tests run it with their own overrides). Throws std::invalid_argument otherwise.
std::string channel_bench_deck(const std::string& scene, long steps);

/// Every module lbdem knows, compiled in or not, in the order they are built.
const std::vector<ModuleEntry>& module_registry();

/// One `lbdem bench NAME`.
struct BenchEntry {
  std::string name;
  bool compiled = false;
  int (*run)(const BenchOptions&) = nullptr;
};
/// Every bench: each module's own (fluid, dem, coupled), then the scenes that need several
/// modules (channel).
std::vector<BenchEntry> bench_registry();

}  // namespace lbdem::scene
