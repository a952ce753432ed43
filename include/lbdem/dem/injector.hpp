// The particle injector of [particles.inject] (physics.md §1.4, §4.6): inserts particles behind
// the inlet plane x = x_lo at the mean-flux rate that keeps a target solid fraction, at
// flux-weighted (or uniform) cross-stream positions, never overlapping a particle or a wall,
// with the local fluid velocity. A crowded inlet delays a particle (it stays due and is tried
// again at the next call); it is never dropped. Reproducible from the deck's seed: every
// position is a counter-based draw keyed by (seed, serial number, attempt), and the state to
// checkpoint is a few numbers (save/load).
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "lbdem/core/real.hpp"
#include "lbdem/dem/kernels/inlet_sampling.hpp"
#include "lbdem/dem/particle_store.hpp"
#include "lbdem/scene/geometry.hpp"

namespace lbdem::io {
class State;
}

namespace lbdem::dem {

/// The fluid velocity (m/s) at a point (m): the coupling's interpolation, or a constant.
using InletFlow = std::function<void(const double x[3], double u[3])>;

/// What [particles.inject] asks for (read from the deck by the particle module).
struct InjectSpec {
  Real solid_fraction = 0.1;    ///< φ: volume fraction (3D), area fraction of circles (2D)
  Real rate = -1;               ///< 1/s; < 0: the mean-flux rate φ Q / V̄_p
  bool flux_weighted = true;    ///< sampling = "flux" (else "uniform")
  Real slab = 0;                ///< m, centres in [x_lo + r, x_lo + r + slab]
  Real start = 0;               ///< s, injection begins at this simulated time
  long long max_attempts = 50;  ///< tries per particle per call
  Real diameter = 10e-6, polydispersity = 0, density = 2600;
  std::uint64_t seed = 1;
};

class Injector {
 public:
  Injector(const InjectSpec& spec, const scene::Geometry& g);

  /// The velocity an injected particle gets, and the u_x the rate and the flux-weighted draw use.
  void set_flow(InletFlow f) { flow_ = std::move(f); }
  bool has_flow() const { return static_cast<bool>(flow_); }

  /// One call per loop step at simulated time t (the solver's time): adds rate × (time since
  /// the last call, from `start` on) to the due count and inserts while one is due. Returns the
  /// number inserted (the caller then asks the solver for a neighbour rebuild).
  long inject(ParticleStore& p, Real t);

  /// Q (3D m³/s, 2D m²/s) through the section at the slab's mid-plane, the bound of u_x on it and
  /// the rate, computed from the flow now (the first call at t ≥ start does this once and keeps
  /// them; check/report use it without keeping).
  struct Rates {
    Real Q = 0, u_max = 0, rate = 0;
    /// The steady count over the whole length this rate and sampling rule give by flux
    /// balance, with centres at least r = d/2 from the walls (monodisperse estimate; the
    /// paper's N̄ normalisation, physics.md §7): below φ V / V_p by the wall exclusion
    /// (flux rule), above it (uniform rule).
    Real steady_count = 0;
  };
  Rates compute_rates() const;

  // Diagnostics (series.csv, run.json, check).
  long long injected() const { return injected_; }
  long long delays() const { return delays_; }
  long long serial() const { return serial_; }
  Real due() const { return due_; }
  Real rate() const { return rate_; }  ///< 0 until injection started
  Real flow_rate() const { return q_; }
  /// φ V / V̄_p: the particle count the target fraction means over the whole domain.
  Real expected_count() const;
  /// V̄_p, m³ (2D: m², the circle).
  Real mean_measure() const;
  const InjectSpec& spec() const { return spec_; }
  const inlet::Section& section() const { return sec_; }
  Real x_lo() const { return x_lo_; }

  /// Checkpoint: everything the injector needs to continue bit for bit, under prefix + "...".
  void save(io::State& s, const std::string& prefix) const;
  void load(const io::State& s, const std::string& prefix);

 private:
  void start_injection(const ParticleStore& p);
  bool place(ParticleStore& p, const std::vector<std::size_t>& near);
  Real ux(Real x, Real y, Real z) const;

  InjectSpec spec_;
  inlet::Section sec_;
  std::array<bool, 3> periodic_{false, false, false};
  std::array<Real, 3> box_lo_{0, 0, 0}, box_hi_{0, 0, 0};
  Real x_lo_ = 0, volume_ = 0;
  InletFlow flow_;
  // state (checkpointed)
  bool started_ = false, have_last_ = false;
  Real last_t_ = 0, due_ = 0, q_ = 0, u_bound_ = 0, rate_ = 0;
  std::int64_t next_id_ = -1;
  long long serial_ = 0, attempt_ = 0, injected_ = 0, delays_ = 0;
};

}  // namespace lbdem::dem
