// The keys every scene has: [simulation], [output] and [geometry]. In lbdem_core, so that a
// module can build a deck of its own (benchmarks) without linking the other modules.
#include "lbdem/scene/common_keys.hpp"

#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/geometry.hpp"

namespace lbdem::scene {

void declare_common_keys(Schema& s) {
  s.table("simulation", "What to simulate and for how long.", false);
  s.integer("simulation.dimension", "-",
            "2 → D2Q9 fluid, particles move in the plane; 3 → D3Q19, spheres in 3D")
      .required()
      .range(2, 3);
  s.real("simulation.end_time", "s", "simulated time to reach (give this or steps)").above(0);
  s.integer("simulation.steps", "-",
            "number of steps of the coarsest module (fluid step when a fluid is present)")
      .at_least(1);
  s.integer("simulation.watchdog_every", "-", "steps between checks for NaN/Inf and runaway values")
      .fallback(100LL)
      .at_least(1);
  s.integer("simulation.seed", "-", "seed of the counter-based random streams")
      .fallback(1LL)
      .at_least(0);
  s.string("simulation.paper_case",
           "the seed paper's Table 2 case this deck reproduces (A.1 ... D.2): check prints the "
           "paper's Re, phi and lambda of this deck beside the table's values")
      .choices({"none", "A.1", "A.2", "A.3", "A.4", "B.1", "B.2", "B.3", "B.4", "C.1", "C.2", "C.3",
                "C.4", "D.1", "D.2"})
      .fallback(std::string("none"));

  s.table("output", "What is written, and how often. Output goes to --out (default out/<deck>).",
          false);
  s.real("output.every", "s", "simulated time between VTK frames")
      .above(0)
      .derived_default("end / 10");
  s.integer("output.frames", "-", "number of VTK frames over the run (instead of every); 0: none")
      .at_least(0);
  s.real("output.series_every", "s", "simulated time between rows of series.csv")
      .above(0)
      .derived_default("end / 100");
  s.boolean("output.vtk", "write VTK frames (fluid_*.vti, particles_*.vtp, run.pvd)")
      .fallback(true);
  s.real("output.checkpoint_every", "s",
         "simulated time between checkpoints (rounded to whole loop steps; give this or "
         "checkpoint_steps); none by default")
      .above(0);
  s.integer("output.checkpoint_steps", "-",
            "loop steps between checkpoints (instead of checkpoint_every); none by default")
      .at_least(1);
  s.boolean("output.checkpoint_at_end", "write a checkpoint when the run reaches its end")
      .fallback(true);
  s.string("output.checkpoint_file",
           "checkpoint file name in the output folder: a plain name ending in .h5 that no other "
           "output of the run has; each checkpoint replaces the previous one atomically "
           "(continue with lbdem run DECK --restart FILE)")
      .fallback(std::string("checkpoint.h5"));
  declare_geometry_keys(s);
}

}  // namespace lbdem::scene
