// The time loop of design.md: builds the modules a deck names and runs them.
#pragma once
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "lbdem/core/diagnostics.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/geometry.hpp"
#include "lbdem/scene/module.hpp"

namespace lbdem::scene {

/// Every key lbdem knows: [simulation], [geometry], [output] and the modules compiled in.
const Schema& full_schema();

struct RunOptions {
  std::filesystem::path out_dir;  ///< default: out/<deck stem>
  int threads = 0;                ///< 0: OpenMP default
  bool progress = true;           ///< print the progress line
};

/// The modules of one deck, connected, in time-loop order (design.md "Architecture"): each
/// loop step runs the particles' sub-steps, then the coupling, then the fluid, then the analysis.
/// `lbdem run` drives it; tests and tools use it to step the production loop themselves.
struct Scene {
  Geometry geometry;
  std::unique_ptr<Module> particles, coupling, fluid, analysis;
  double dt = 0;   ///< s, one step of the loop (the fluid step when there is a fluid)
  long n_sub = 1;  ///< particle sub-steps per loop step
  long steps = 0;  ///< loop steps to run
  double frame_every = 0, series_every = 0;  ///< s; 0 = never

  std::vector<Module*> all() const {
    std::vector<Module*> m;
    for (Module* p : {particles.get(), coupling.get(), fluid.get(), analysis.get()})
      if (p) m.push_back(p);
    return m;
  }
  void initialize();
  void step();  ///< one loop step
};

/// Build (and connect) the modules a deck names; nothing is allocated. Throws DeckError.
Scene build_scene(const Deck& deck);

/// `lbdem check`: derived numbers and warnings, nothing allocated. Throws DeckError.
Report check(const Deck& deck);
/// `lbdem run`: returns a process exit code (kExitOk, kExitRefused, kExitWatchdog, ...).
int run(const Deck& deck, const RunOptions& options);

}  // namespace lbdem::scene
