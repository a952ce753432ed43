// The one place that knows which modules this build holds (design.md: modules a build leaves
// out cost nothing). Everything else goes through module_registry().
#include "lbdem/scene/registry.hpp"
#if LBDEM_WITH_FLUID
#include "lbdem/fluid/fluid_module.hpp"
#endif
#if LBDEM_WITH_DEM
#include "lbdem/dem/dem_module.hpp"
#endif
#if LBDEM_WITH_COUPLING
#include "lbdem/coupling/coupling_module.hpp"
#endif
#if LBDEM_WITH_ANALYSIS
#include "lbdem/analysis/analysis_module.hpp"
#endif

namespace lbdem::scene {

namespace {

std::vector<ModuleEntry> build_registry() {
  std::vector<ModuleEntry> r;
  ModuleEntry fluid{
      "fluid", {"fluid", "porosity"}, false, "-DLBDEM_WITH_FLUID=ON", nullptr, nullptr, "fluid",
      nullptr};
#if LBDEM_WITH_FLUID
  fluid.compiled = true, fluid.declare_keys = fluid::declare_keys, fluid.make = fluid::make_module;
  fluid.bench = fluid::run_bench;
#endif
  r.push_back(fluid);
  ModuleEntry dem{"particles", {"particles"}, false, "-DLBDEM_WITH_DEM=ON",
                  nullptr,     nullptr,       "dem", nullptr};
#if LBDEM_WITH_DEM
  dem.compiled = true, dem.declare_keys = dem::declare_keys, dem.make = dem::make_module;
  dem.bench = dem::run_bench;
#endif
  r.push_back(dem);
  ModuleEntry cpl{"coupling", {"coupling"}, false,     "-DLBDEM_WITH_FLUID=ON -DLBDEM_WITH_DEM=ON",
                  nullptr,    nullptr,      "coupled", nullptr};
#if LBDEM_WITH_COUPLING
  cpl.compiled = true, cpl.declare_keys = coupling::declare_keys, cpl.make = coupling::make_module;
  cpl.bench = run_coupled_bench;
#endif
  r.push_back(cpl);
  ModuleEntry ana{
      "analysis", {"analysis"}, false,      "-DLBDEM_WITH_DEM=ON -DLBDEM_WITH_ANALYSIS=ON",
      nullptr,    nullptr,      "analysis", nullptr};
#if LBDEM_WITH_ANALYSIS
  ana.compiled = true, ana.declare_keys = analysis::declare_keys;
  ana.make = analysis::make_module, ana.bench = analysis::run_bench;
#endif
  r.push_back(ana);
  return r;
}

}  // namespace

const std::vector<ModuleEntry>& module_registry() {
  static const std::vector<ModuleEntry> registry = build_registry();
  return registry;
}

std::vector<BenchEntry> bench_registry() {
  std::vector<BenchEntry> b;
  for (const ModuleEntry& m : module_registry()) b.push_back({m.bench_name, m.compiled, m.bench});
  BenchEntry channel{"channel", false, nullptr};
#if LBDEM_WITH_COUPLING
  channel.compiled = true, channel.run = run_channel_bench;
#endif
  b.push_back(channel);
  return b;
}

}  // namespace lbdem::scene
