// A physics module joins the time loop through this interface (design.md: one loop composes
// modules; a module a deck does not name is never created). Hot loops live inside step();
// nothing here is called per cell or per particle.
#pragma once
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "lbdem/core/diagnostics.hpp"

namespace lbdem::io {
class State;
}

namespace lbdem::scene {

class Deck;
class Schema;

using NamedValues = std::vector<std::pair<std::string, double>>;

/// Where a module sits in the time loop (design.md "Architecture"): each loop step runs
/// the particles' sub-steps, then the coupling (exchange for the fluid), then the fluid, then
/// the analysis (which only reads the others).
enum class Role { kParticles, kCoupling, kFluid, kAnalysis };

class Module {
 public:
  virtual ~Module() = default;
  virtual std::string name() const = 0;  ///< "fluid", "particles", "coupling", "analysis"
  virtual Role role() const = 0;
  /// Called once every module of the scene exists, before report() and initialize(): a
  /// module that joins others (the coupling) finds them here.
  virtual void connect(const std::vector<Module*>& /*scene*/) {}
  /// Called at the start of every loop step, before any module steps.
  virtual void pre_step() {}
  /// Allocate fields and set the initial state. The constructor only reads the deck and
  /// derives numbers (so `lbdem check` costs nothing); initialize() does the work.
  virtual void initialize() = 0;
  /// Natural time step of the module, s.
  virtual double dt() const = 0;
  /// Fluid steps per loop step this module asks for (the coupling over a frozen fluid: its
  /// drag refresh interval); 1 for the others.
  virtual long loop_interval() const { return 1; }
  /// The scene's loop step (s), told once by build_scene after it is chosen: a module that
  /// schedules by loop steps (the analysis) must not assume it is its own or the fluid's step.
  virtual void set_loop_dt(double /*dt_s*/) {}
  /// Use this step instead (sub-cycling: never larger than dt()).
  virtual void set_dt(double dt_s) = 0;
  /// Advance by one step.
  virtual void step() = 0;
  /// Called after the fluid's step of every loop step, before the analysis (the coupling closes
  /// an interval's momentum balance there, so output and checkpoints see it closed).
  virtual void post_step() {}
  /// Advance by `count` steps (the particles' sub-steps of one loop step): step() `count` times
  /// unless the module has a faster way to the same answer (the particles' multi-rate windows).
  virtual void substeps(long count) {
    for (long k = 0; k < count; ++k) step();
  }
  /// Lattice-node updates per step (for MLUPS); 0 when not a lattice module.
  virtual double cell_updates_per_step() const { return 0; }
  /// Particles advanced per step (for particle-steps/s); 0 when the module moves no particles.
  virtual double particle_updates_per_step() const { return 0; }
  /// Write this module's frame files into dir (atomically); return their file names
  /// (relative to dir) for run.pvd.
  virtual std::vector<std::string> write_frame(const std::filesystem::path& dir, long frame) = 0;
  /// The frame just written was a scheduled one (not the forced last frame of a stop or of the
  /// end): what write_frame() added to the module's state belongs to the uninterrupted run, and
  /// a checkpoint keeps it; what an unscheduled frame added is left out of the checkpoint.
  virtual void output_scheduled() {}
  /// Scalars for series.csv: same names in the same order at every call.
  virtual void series(NamedValues& out) const = 0;
  /// Derived numbers and warnings/refusals for `lbdem check`, the run log and run.json.
  virtual void report(Report& r) const = 0;
  /// Watchdog: throw WatchdogError naming step, place and value on NaN/Inf/out of bounds.
  virtual void check_health(long step) const = 0;
  /// Final results for run.json "results" (validation errors against analytic answers).
  virtual void results(NamedValues& /*out*/) const {}
  /// Memory held by the module, bytes (for the check estimate).
  virtual double memory_bytes() const { return 0; }
  /// Short text for the progress line (e.g. "N=1000").
  virtual std::string progress_note() const { return {}; }
  /// Checkpoint (design.md: HDF5): write everything needed to continue bit for bit into s,
  /// names prefixed by name() + "/". Called between loop steps.
  virtual void save(io::State& /*s*/) const {}
  /// Restart: read back what save() wrote; called after initialize(), replacing its state.
  /// Throws io::StateError on a missing or mismatched entry.
  virtual void load(const io::State& /*s*/) {}
  /// The run folder, called by run() before initialize(): for a module that writes files of
  /// its own (the analysis' CSV tables) besides the frames.
  virtual void set_output_dir(const std::filesystem::path& /*dir*/) {}
  /// Called once after the last loop step (completed, or stopped by the watchdog): write what
  /// is still unwritten.
  virtual void finish() {}
};

}  // namespace lbdem::scene
