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
  /// Continue from this checkpoint (io/checkpoint.hpp): the deck must be the one that wrote it
  /// except for simulation.end_time/steps and [output]. Empty: start from the initial state.
  std::filesystem::path restart;
  /// Tests: behave as if SIGTERM arrived during this loop step (checkpoint, exit
  /// kExitInterrupted); -1: only a real SIGINT/SIGTERM does.
  long stop_after_step = -1;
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
  long checkpoint_every = 0;                 ///< loop steps between checkpoints; 0 = never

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
/// SIGINT/SIGTERM only set the stop flag (core/stop.hpp) while this lives: `lbdem run` makes one
/// before it reads the deck, so that a signal during start-up ends the run cleanly too (run()
/// keeps the flag a signal set before it started).
class SignalScope {
 public:
  SignalScope();
  ~SignalScope();
  SignalScope(const SignalScope&) = delete;
  SignalScope& operator=(const SignalScope&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `lbdem run`: returns a process exit code (kExitOk, kExitRefused, kExitWatchdog,
/// kExitInterrupted, ...). SIGINT/SIGTERM during the run: the current step completes, series.csv,
/// a last frame and a checkpoint are written, run.json says "interrupted".
int run(const Deck& deck, const RunOptions& options);

/// The deck's physics as text, one "key = value" line per resolved key and one line per table
/// present: everything except what a restart may change (simulation.end_time, simulation.steps
/// and the [output] table). A checkpoint stores it and refuses a deck whose text differs.
std::string deck_physics(const Deck& deck);

/// `lbdem check DECK --restart FILE`: why the checkpoint does not fit this deck (another deck,
/// format version, corrupt file, beyond the deck's end), or "" when it does. Reads the file.
std::string restart_mismatch(const Deck& deck, const std::filesystem::path& checkpoint);

}  // namespace lbdem::scene
