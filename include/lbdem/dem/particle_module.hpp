// The particle (DEM) module: reads [particles], owns a DemSolver, writes particles_*.vtp,
// series, report and validation results. Tests reach the solver through dynamic_cast.
// With [particles.inject] it owns an Injector too (injector.hpp): pre_step() inserts the
// particles due at the inlet (rate × time since the last loop step, at the solver's time) and
// asks the solver for a neighbour rebuild; the outlet removal is the solver's
// remove_outside_x (open x ends). The inlet flow (velocity at a point) comes from the coupling
// (set_inlet_flow, in its connect()) or, without a fluid, from particles.inject.velocity.
// save()/load() write the injector's state under "particles/inject/".
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lbdem/dem/dem_solver.hpp"
#include "lbdem/dem/injector.hpp"
#include "lbdem/dem/time_step.hpp"
#include "lbdem/scene/geometry.hpp"
#include "lbdem/scene/module.hpp"

namespace lbdem::dem {

class ValidationProbe;

/// One particle of the initial state (deck list or generated fill).
struct InitialParticle {
  Real x[3], v[3], r;
  std::uint8_t flags;
};

/// What the [particles.init] table asks for (read in the constructor, generated in initialize()).
struct InitSpec {
  std::string mode = "lattice";  ///< lattice | random | list
  Real solid_fraction = 0;
  long long count = -1;
  std::array<Real, 3> region_lo{}, region_hi{};
  Real velocity_rms = 0;
  std::array<Real, 3> mean_velocity{0, 0, 0};
  bool zero_momentum = true;
  std::vector<InitialParticle> list;  ///< list mode
  long long max_attempts = 100;
  std::uint64_t seed = 1;
  bool frozen = false;  ///< freeze every initial particle (fixed bed)
};

/// The deck of `lbdem bench dem` (the LAMMPS in.bench_jkr system) for n³ particles at solid
/// fraction phi (dem_bench.cpp).
std::string bench_deck(int n, double phi, long steps, long long seed);

class ParticleModule : public scene::Module {
 public:
  ParticleModule(const scene::Deck& deck, const scene::Geometry& geom);
  std::string name() const override { return "particles"; }
  scene::Role role() const override { return scene::Role::kParticles; }
  void initialize() override;
  /// Injection (when [particles.inject] is present): the particles due at the solver's time.
  void pre_step() override;
  double dt() const override { return solver_ ? solver_->dt() : cfg_.dt; }
  void set_dt(double dt_s) override;
  void step() override;
  /// The sub-steps of one loop step: DemSolver::advance() (multi-rate when the deck allows).
  void substeps(long count) override;
  std::vector<std::string> write_frame(const std::filesystem::path& dir, long frame) override;
  void series(scene::NamedValues& out) const override;
  void report(Report& r) const override;
  void check_health(long step) const override;
  void results(scene::NamedValues& out) const override;
  double memory_bytes() const override;
  std::string progress_note() const override;
  /// Checkpoint: the solver's full state (DemSolver::save) and the injector's under "particles/".
  void save(io::State& s) const override;
  void load(const io::State& s) override;

  /// The fluid velocity (m/s) at a point (m) for the injector (rate, flux-weighted sampling,
  /// the injected particle's velocity). The coupling sets it; it is first called at the first
  /// pre_step() of the loop (and by report()). No-op without [particles.inject].
  void set_inlet_flow(InletFlow f);
  /// The injector, or null without [particles.inject].
  const Injector* injector() const { return injector_.get(); }
  double particle_updates_per_step() const override {
    return solver_ ? static_cast<double>(solver_->particles().size()) : 0.0;
  }

  /// Attach forces the DEM does not know (fluid drag, ...). Its relaxation_time() enters the
  /// automatic step as the drag criterion (τ/5, physics.md §4.7); without a deck dt the step
  /// is lowered accordingly (call before the time loop asks dt()).
  void set_external_force(std::shared_ptr<ExternalForce> f);

  /// Extra per-particle arrays for particles_*.vtp (e.g. the coupling's fluid force): a
  /// function filling `name`, `components` and f64 for the current slots.
  using FrameField = std::function<void(const ParticleStore&, std::string& name, int& components,
                                        std::vector<double>& values)>;
  void add_frame_field(FrameField f) { frame_fields_.push_back(std::move(f)); }

  DemSolver& solver() { return *solver_; }
  const DemSolver& solver() const { return *solver_; }
  const DemConfig& config() const { return cfg_; }
  /// kg/m³, the particles' density (deck).
  Real density() const { return density_; }

 private:
  void generate(std::vector<InitialParticle>& out) const;
  void read_inject(const scene::Deck& d);
  void report_inject(Report& r) const;

  scene::Geometry geom_;
  DemConfig cfg_;
  InitSpec init_;
  Real diameter_ = 0, polydispersity_ = 0, density_ = 0, youngs_ = 0, poisson_ = 0;
  Real restitution_ = 1, surface_energy_ = 0, impact_speed_ = 0, safety_ = 1, dt_auto_ = 0;
  bool allow_unsafe_ = false, dt_given_ = false, all_frozen_ = false, multirate_ = true,
       islands_ = true;
  std::string dt_source_, auto_source_, vcase_ = "none";
  std::vector<TimeStepCriterion> criteria_;
  TimeStepInputs ts_inputs_;
  std::shared_ptr<ExternalForce> external_;
  std::vector<FrameField> frame_fields_;
  std::vector<Diagnostic> diagnostics_;
  std::unique_ptr<DemSolver> solver_;
  std::shared_ptr<ValidationProbe> probe_;  // validation case (dem_probe.cpp)
  std::unique_ptr<Injector> injector_;      // [particles.inject]
  Real ke0_ = 0;
};

}  // namespace lbdem::dem
