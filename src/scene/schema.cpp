// The one place that assembles every deck key: the common tables (common_keys.cpp) and those
// of each module compiled in.
#include "lbdem/scene/common_keys.hpp"
#include "lbdem/scene/simulation.hpp"
#if LBDEM_WITH_FLUID
#include "lbdem/fluid/fluid_module.hpp"
#endif
#if LBDEM_WITH_DEM
#include "lbdem/dem/dem_module.hpp"
#endif

namespace lbdem::scene {

namespace {

Schema build_schema() {
  Schema s;
  declare_common_keys(s);
#if LBDEM_WITH_FLUID
  fluid::declare_keys(s);
#else
  for (const char* t : {"fluid", "porosity"})
    s.disabled_table(t,
                     "this lbdem was built without the fluid module: rebuild with "
                     "-DLBDEM_WITH_FLUID=ON");
#endif
#if LBDEM_WITH_DEM
  dem::declare_keys(s);
#else
  s.disabled_table("particles",
                   "this lbdem was built without the DEM module: rebuild with -DLBDEM_WITH_DEM=ON");
#endif
  return s;
}

}  // namespace

const Schema& full_schema() {
  static const Schema schema = build_schema();
  return schema;
}

}  // namespace lbdem::scene
