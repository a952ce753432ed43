// Every [analysis] key (docs/deck.md is generated from these doc strings; docs/analysis.md says
// what each output holds).
#include <string>
#include <vector>

#include "lbdem/analysis/analysis_module.hpp"
#include "lbdem/scene/deck.hpp"

namespace lbdem::analysis {

void declare_keys(scene::Schema& s) {
  s.table("analysis",
          "In-run analysis of the particles (physics.md §7, docs/analysis.md): N_tot, aggregates "
          "(union-find over active contacts), plane crossings by aggregate size, velocity "
          "profiles, pressure drop. Writes aggregates.csv, crossings.csv, profiles.csv and, "
          "with a fluid, pressure.csv and fluid_profile.csv into the run folder. Needs "
          "[particles].");
  s.real("analysis.every", "s",
         "interval between analysis steps; 0: every loop step. Crossings need the aggregates to "
         "move much less than their size between two steps")
      .fallback(0.0)
      .at_least(0);
  s.real("analysis.start", "s",
         "statistics (crossings, the default profile window, the N_tot mean) start here: after "
         "the initial filling (the paper: t·U/H ≥ 10)")
      .fallback(0.0)
      .at_least(0);
  s.reals("analysis.planes", "-",
          "x positions of the counting planes in units of the width W (2D and ducts: the "
          "height H; pipe: the diameter 2R), each within [0, L/W]")
      .fallback(std::vector<double>{2, 4, 6})
      .at_least(0)
      .length(1, 64);
  s.boolean("analysis.crossing_events",
            "also write crossing_events.csv: one row per counted crossing (time, plane, size, "
            "direction, the aggregate's centre across the section), so that crossings can be "
            "counted over any time window and any part of the section (e.g. 2D against 3D over "
            "the same flow-through times and the same core of the section)")
      .fallback(false);
  s.integer("analysis.size_classes", "-",
            "aggregate size classes of crossings.csv: sizes 1 to size_classes-1, and a last "
            "class for all sizes from size_classes up")
      .fallback(20LL)
      .range(2, 100000);
  s.integer("analysis.profile_bins", "-",
            "bins across the width for profiles.csv (slab: y in [0, W]; radial: r in [0, R])")
      .fallback(40LL)
      .range(1, 100000);
  s.reals("analysis.profile_window", "s",
          "[t0, t1]: time window of the profile averages (and of the N_tot and pressure-drop "
          "means)")
      .length(2, 2)
      .at_least(0)
      .derived_default("from analysis.start to the end of the run");
  s.string("analysis.profile_mode",
           "slab: bins in y over the whole section (2D, 3D default); radial: bins in the "
           "distance r from the pipe axis (pipe only)")
      .fallback(std::string("slab"))
      .choices({"slab", "radial"});
  s.real("analysis.fluid_profile_at", "-",
         "x/W of the instantaneous fluid velocity profile of fluid_profile.csv (the paper's Fig. "
         "15), written at every frame and at the end")
      .fallback(6.0)
      .at_least(0);
  s.real("analysis.reference_count", "-",
         "steady N_tot of the same scene without adhesion: the normaliser of N̄_tot. Without "
         "it: the ideal φV/V_p when the deck has particles.inject.solid_fraction, else N_tot "
         "at the first analysis step at or after analysis.start")
      .at_least(1);  // a count: below one particle the normalised N̄_tot is meaningless
}

}  // namespace lbdem::analysis
