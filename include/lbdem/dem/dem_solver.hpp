// The particle solver: velocity Verlet (physics.md §4.2) over the particle store, contacts from
// the half neighbour list evaluated once into a contact array and gathered per particle in a
// fixed order (§4.9: bitwise identical results for any thread count), walls (§4.6), body force
// and an external-force hook (fluid coupling).
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "lbdem/analysis/kernels/union_find.hpp"
#include "lbdem/dem/contact/contact_law.hpp"
#include "lbdem/dem/neighbors/neighbor_list.hpp"
#include "lbdem/dem/particle_store.hpp"
#include "lbdem/dem/walls/walls.hpp"

namespace lbdem::io {
class State;
}

namespace lbdem::dem {

/// δ/δ_c below which an implicit aggregate's contact may not go (islands.cpp).
Real island_min_overlap_ratio();

/// Per-particle force/torque arrays an external force adds into (N, N m), indexed by slot.
struct ForceArrays {
  Real *fx, *fy, *fz, *tx, *ty, *tz;
};

/// Linear drag toward a velocity, per particle slot: F_drag = K (u − v), K in kg/s, u in m/s.
struct DragArrays {
  Real *K, *ux, *uy, *uz;
};

/// Hook for forces the DEM does not know (fluid drag, ...). Called once per step after the
/// drift (and after a neighbour rebuild, if any: slots are those of the sorted store), with
/// positions x^{n+1} and half-step velocities v^{n+1/2} (physics.md §4.2).
class ExternalForce {
 public:
  virtual ~ExternalForce() = default;
  /// Add the non-drag forces and torques (arrays zeroed, size n). With has_drag(), the linear
  /// drag K (u − v) must NOT be added here: it comes from drag().
  virtual void add(const ParticleStore& p, Real time, ForceArrays f) = 0;
  /// Shortest drag relaxation time m/K_p it imposes (s), for the time-step criterion.
  virtual Real relaxation_time() const { return std::numeric_limits<Real>::infinity(); }
  /// True if drag() supplies a linear drag (then integrated exactly in the kicks).
  virtual bool has_drag() const { return false; }
  /// Fill K and u for every slot (arrays zeroed, size n), called right after add() with the same
  /// positions x^{n+1} and half-step velocities v^{n+1/2}.
  virtual void drag(const ParticleStore& /*p*/, Real /*time*/, DragArrays /*d*/) {}
  /// True when add() (drag()) would write exactly what its last call wrote, for the same
  /// slots: the solver then keeps the arrays of that call instead of calling it again (the
  /// coupling's fields are frozen within a fluid step, and a Stokes K does not depend on v).
  /// step() asks them once before its drift, for the whole step, so they may depend on the slot
  /// order and the hook's own state, not on the particles' x or v of the step; a step that
  /// rebuilds the neighbour list (new slot order) asks them again.
  virtual bool add_unchanged(const ParticleStore& /*p*/) const { return false; }
  virtual bool drag_unchanged(const ParticleStore& /*p*/) const { return false; }
};

/// Which contact slots are switched on (runtime; the solver picks the template once per sweep).
struct ContactChoice {
  bool jkr = true;         ///< particle-particle normal: JKR (true) or Hertz
  bool damping = true;     ///< Tsuji normal (and tangential) dashpot
  bool tangential = true;  ///< Mindlin sliding spring with Coulomb limit
  bool rolling = false;    ///< Dominik-Tielens rolling resistance (JKR only)
  bool twisting = false;   ///< Marshall twisting resistance
  bool wall_jkr = true;    ///< particle-wall normal: JKR or Hertz
};

struct DemConfig {
  int dimension = 3;
  std::array<Real, 3> lo{0, 0, 0}, hi{0, 0, 0};
  std::array<bool, 3> periodic{false, false, false};
  bool remove_outside_x = false;  ///< open x ends: particles with x outside [lo, hi] are removed
  std::vector<Wall> walls;
  ContactChoice choice;
  contact::ContactMaterial pair, wall;
  bool freeze_walls = false;  ///< the paper's freeze wall (physics.md §4.6)
  Real dt = 1e-8;             ///< s
  Real skin = 0;              ///< m, Verlet skin
  Real max_radius = 0;        ///< m, largest radius that will ever be present (cell size)
  V3 gravity;                 ///< m/s², body force per unit mass
};

/// Particles from which DemSolver::step() runs its one team per step on every thread (below: one
/// thread). One parallel region per step with two barriers costs a few microseconds; from a few
/// hundred particles the sweeps are worth it (docs/performance.md, "Time to solution").
inline constexpr std::size_t kStepParallelMin = 256;

/// Wall time of the solver's phases, accumulated since construction (s; steady_clock at phase
/// boundaries, never inside a particle loop). Diagnostics only: not part of the state.
struct DemPhaseTimes {
  double integrate = 0;  ///< first half kick + drift (the fork of the step's team included)
  double neighbors = 0;  ///< neighbour rebuilds (sort, list, history carried over)
  double contacts = 0;   ///< pair sweep + gather + wall sweep + second half kick
  double hooks = 0;      ///< external-force calls (fluid drag and stresses from the coupling)
  double multirate = 0;  ///< advance(): classifying the free particles and their free flights
  long steps = 0;
  int team = 0;  ///< threads of the last step's team (1 below kStepParallelMin)
};

/// What advance() did (diagnostics, not part of the state): particle-steps taken at the contact
/// step and skipped by free flights, windows, and windows that ended before their last sub-step.
struct MultirateStats {
  long windows = 0;         ///< multi-rate windows run
  long early = 0;           ///< ended early (a busy particle left its allowance, a rebuild, ...)
  long declined = 0;        ///< classified, but too few free particles: plain steps instead
  double busy = 0;          ///< particle-steps at the contact step inside windows
  double free = 0;          ///< particle-steps replaced by free flights
  double island = 0;        ///< particle-steps replaced by implicit aggregate steps
  long island_rejects = 0;  ///< island solves that failed, contacts that left the band, pairs
                            ///< apart that overlap after an island step (should stay 0)
  long island_excess = 0;   ///< island members that moved beyond their bound (no overlap)
};

/// Statistics for series.csv and the checks (all deterministic: serial sums).
struct DemStats {
  Real kinetic_energy = 0;  ///< J, translational + rotational
  Real max_speed = 0;       ///< m/s
  long contacts = 0;        ///< active particle-particle contacts
  long wall_contacts = 0;   ///< active particle-wall contacts
  long frozen = 0;          ///< frozen particles
};

class DemSolver {
 public:
  explicit DemSolver(DemConfig cfg);

  ParticleStore& particles() { return p_; }
  const ParticleStore& particles() const { return p_; }
  const DemConfig& config() const { return cfg_; }

  /// Build neighbours and the initial forces (call after adding particles, before step()).
  void initialize();
  void step();
  /// Advance m steps of dt (the sub-steps of one loop step). With multi-rate on (docs/dem.md,
  /// "Multi-rate sub-steps") the first is a plain step(); for the others a particle with no partner
  /// or wall within its reach over the remaining sub-steps (bounded by its exact drag flight) is
  /// "free": it takes one exact flight under its constant drag and forces instead of the
  /// sub-steps, while the busy ones take the contact step. A busy particle that leaves its
  /// allowance, a needed rebuild or an outlet crossing ends the window early at that sub-step;
  /// the free particles then catch up to the same time, so no contact is ever missed. Same
  /// bits for any thread count; off (or drag that depends on v): m plain steps.
  void advance(long m);
  void set_multirate(bool on) { multirate_ = on; }
  /// Implicit aggregates inside multi-rate windows (src/dem/islands.cpp, docs/dem.md): used
  /// where the contact law has normal forces only (JKR, no sliding, rolling or twisting).
  void set_islands(bool on) { islands_ = on; }
  bool islands() const { return islands_; }
  /// Whether a contact law allows implicit aggregates (normal-only JKR).
  static bool islands_allowed(const ContactChoice& c) {
    return c.jkr && !c.tangential && !c.rolling && !c.twisting;
  }
  bool multirate() const { return multirate_; }
  const MultirateStats& multirate_stats() const { return mr_; }
  Real dt() const { return cfg_.dt; }
  void set_dt(Real dt) { cfg_.dt = dt, kick_nc_ = 0; }
  Real time() const { return time_; }
  long steps() const { return steps_; }
  /// A hook with has_drag() allocates the per-particle drag accumulators (ParticleStore jx, jy, jz,
  /// kdt); any other hook (or none) frees them.
  void set_external_force(std::shared_ptr<ExternalForce> f);
  /// Body acceleration on every particle (m/s², particles.gravity plus what a coupling adds:
  /// buoyancy, the fluid drive's share).
  void set_gravity(V3 g) { cfg_.gravity = g; }
  /// Zero the drag accumulators jx, jy, jz, kdt of every particle (the coupling
  /// calls it at the start of each fluid step; the window then runs from the current time to
  /// the time of the last step() since, both half kicks of every step included).
  void clear_drag_accumulators() { p_.clear_drag_accumulators(); }
  /// Whether the last force evaluation had a linear drag (the next first half kick uses it).
  bool drag_active() const { return drag_on_; }
  /// Force a neighbour rebuild before the next force evaluation (insertion, flags changed).
  void request_rebuild() { need_rebuild_ = true; }

  DemStats stats() const;
  const DemPhaseTimes& phase_times() const { return times_; }
  /// Team size of step(): adaptive (default) runs windows of steps with the full team, now and
  /// then one with a single thread, and keeps the faster (on a loaded machine a spinning team
  /// can be ten times slower than one thread). Any team gives the same bits, so this changes
  /// only the speed. Off (or LBDEM_DEM_TEAM=all in the environment): always the full team;
  /// LBDEM_DEM_TEAM=one: always one thread.
  void set_adaptive_team(bool on) { team_.adaptive = on; }
  long removed() const { return removed_; }
  long rebuilds() const { return rebuilds_; }
  std::size_t pair_count() const { return nl_.pi.size(); }
  /// Number of active contacts of each particle slot (output).
  std::vector<std::int32_t> contacts_per_particle() const;
  /// Aggregate label per slot: smallest id of its connected component of active contacts.
  std::vector<std::int32_t> aggregate_labels() const;
  /// Slot pairs (i, j) of the active particle-particle contacts (JKR: history flag set, i.e.
  /// δ above the break overlap; Hertz: δ > 0), in contact-array order (the analysis' graph).
  void active_contacts(std::vector<std::array<std::int32_t, 2>>& out) const;

  // Validation probes (cheap, by search): contact between particles with ids a and b.
  struct PairProbe {
    bool listed = false, active = false;
    Real delta = 0, F_n = 0, F_t = 0, a = 0;  ///< F_n: normal component of the force on a
                                              ///< along the a→b normal, repulsive positive
  };
  PairProbe probe_pair(std::int64_t id_a, std::int64_t id_b) const;
  /// Contact of particle `id` with wall `w` during the last force evaluation.
  void set_wall_probe(std::int64_t id, int wall) { probe_id_ = id, probe_wall_ = wall; }
  const contact::ContactOut& wall_probe() const { return wall_probe_out_; }
  bool wall_probe_active() const { return wall_probe_active_; }
  std::size_t memory_bytes() const;
  /// Checkpoint (dem_state.cpp): the full solver state under `prefix` (e.g. "particles/"): the
  /// store in slot order with the forces of the last evaluation and the positions at the last
  /// build, the neighbour list, per-pair history, keys, constants, cached forces and touch
  /// flags, the hook's force and drag arrays of the last evaluation, time, counters and flags
  /// (need_rebuild_, drag_on_). load() after initialize() restores it exactly: the next step
  /// takes the same floating-point path as the uninterrupted run (no forced rebuild).
  void save(io::State& s, const std::string& prefix) const;
  /// Throws io::StateError on a missing entry or one that does not fit this deck.
  void load(const io::State& s, const std::string& prefix);
  /// Largest overlap of an active particle-particle contact divided by the smaller radius.
  Real max_overlap_ratio() const;

 private:
  struct PairConst {
    Real R, m;  ///< R*, m* (m* = 0: both fixed, skip)
    contact::JkrConstants jkr;
    Real r_break;  ///< m, centre distance beyond which an active contact has broken
  };
  /// What the second particle of pair k needs: F = force on the first particle (the second
  /// gets -F); T = n × F_t without rolling/twisting (torques r_i T and r_j T), else T_j.
  struct PairForce {
    V3 F, T;
  };

  void rebuild();
  void compute_forces(bool kick);
  /// From pair k's first particle to its second: x_j + image shift − x_i (m).
  V3 pair_vector(std::int64_t k) const {
    const auto i = static_cast<std::size_t>(nl_.pi[static_cast<std::size_t>(k)]),
               j = static_cast<std::size_t>(nl_.pj[static_cast<std::size_t>(k)]);
    const V3 s = nl_.shift[nl_.shift_code[static_cast<std::size_t>(k)]];
    return V3{p_.x[j] + s.x - p_.x[i], p_.y[j] + s.y - p_.y[i], p_.z[j] + s.z - p_.z[i]};
  }
  /// Pair k joins two fixed particles (m* = 0): it never interacts.
  bool pair_fixed(std::int64_t k) const {
    return !mono_ && pc_[static_cast<std::size_t>(k)].m == 0;
  }
  // The sweeps and kicks run over the slots act[0..na) (act == nullptr: all slots 0..na), the
  // particles integrated at the contact step (advance(): the busy ones).
  template <class S, bool kMono>
  void pair_sweep(const std::int32_t* act, std::size_t na);
  template <class SW, bool kWalls>
  void particle_sweep(bool kick, const std::int32_t* act, std::size_t na);
  void dispatch_pairs();
  void dispatch_particles(bool kick);
  /// Both force sweeps, called by every thread of a team (step() or compute_forces).
  void force_team(bool kick, const std::int32_t* act, std::size_t na);
  /// First half kick + drift without drag (orphaned `omp for`, max displacement² reduced).
  void kick_drift(Real& maxd2, const std::int32_t* act, std::size_t na);
  /// Whether compute_forces would call the hook (its arrays are not those of its last call).
  bool hook_call_needed() const;
  /// Flag particles (of act[0..na), or all) outside [lo, hi] along x for removal; 1 if any.
  int mark_outside_x(const std::int32_t* act, std::size_t na);
  // --- multi-rate (multirate.cpp)
  bool multirate_ = false;
  MultirateStats mr_;
  /// One window of at most L sub-steps; returns the sub-steps done (≥ 1).
  long multirate_window(long L);
  /// Free and busy lists for a window of duration T; false when it is not worth it.
  bool classify_window(Real T);
  /// Free particles from the window start to Ts: x(Ts) exact, v at Ts (whole) or at Ts − Δt/2
  /// (the next force evaluation's second half kick brings it to Ts), accumulators over the same
  /// time; max displacement² since the last build.
  void sync_free(Real Ts, bool whole, Real& maxd2);
  std::vector<std::int32_t> busy_, free_;  ///< slots, ascending
  // --- implicit aggregates (islands.cpp)
  bool islands_ = false;
  bool skin_limited_ = false;  ///< the last classification asked for a rebuild first
  long mr_cap_ = 0;            ///< longest window for the rest of this advance()
  bool islands_usable() const;
  /// Islands of the window from the candidates (mr_cand_ 4 → 3 member, 0 busy); returns members.
  long form_islands();
  /// One backward Euler step of length Ts for every island; max displacement² since the build.
  void solve_islands(Real Ts, Real& maxd2);
  std::vector<std::int32_t> island_;           ///< member slots grouped by island
  std::vector<std::int64_t> island_first_{0};  ///< CSR offsets of the islands in island_
  std::vector<std::int32_t> eval_;             ///< busy and island slots, ascending
  std::vector<std::uint8_t> mr_iok_, island_bad_;
  std::vector<std::int32_t> mr_loc_, island_head_, island_count_;
  analysis::UnionFind island_uf_;
  std::vector<std::uint8_t> mr_cand_;  ///< per slot: free candidate, then free
  std::vector<Real> mr_d_, mr_reach_;  ///< per slot: free flight bound, reach for partners
  /// Per slot, a free candidate's flight split as x0 + v∞ t + e(t), |e(t)| ≤ mr_e_ over the
  /// window (mr_vinf_: v∞, 3 per slot): two free flights stay within |v∞_i − v∞_j| T + e_i + e_j
  /// of their start's separation (classify_window's pair test between free candidates).
  std::vector<Real> mr_vinf_, mr_e_;
  std::vector<Real> mr_allow2_;             ///< per busy index: allowance² of its displacement
  std::vector<std::array<Real, 3>> mr_x0_;  ///< per busy index: position at the window start

  DemConfig cfg_;
  ParticleStore p_;
  NeighborList nl_;
  /// Packed position + radius for the pair sweep's scattered reads of the partner j (one
  /// cache line instead of four SoA lines), refreshed by the drift and at every rebuild.
  struct PosR {
    Real x, y, z, r;
  };
  std::vector<PosR> posr_;
  void pack_all();
  std::vector<PairConst> pc_;  ///< per-pair constants (empty when mono_)
  bool mono_ = false;          ///< one radius, no fixed particles: constants in mono_c_
  PairConst mono_c_{};
  std::vector<ContactHistory> hist_;
  std::vector<std::uint64_t> key_;       ///< (min id << 32) | max id
  std::vector<std::uint8_t> first_min_;  ///< first particle of the pair has the smaller id
  std::vector<PairForce> pf_;
  std::vector<std::uint8_t> touch_;  ///< pf_[k] holds this step's force (else it is stale)
  std::vector<std::pair<std::uint64_t, std::int64_t>> old_keys_;
  std::vector<std::int32_t> perm_;
  std::shared_ptr<ExternalForce> external_;
  std::vector<Real> ext_[6];
  /// K, u_x, u_y, u_z per slot from the last force evaluation (drag()): used by its second half
  /// kick and by the first half kick of the next step. Refilled at every evaluation, so they
  /// need not follow permute() (the rebuild comes between the first kick and the evaluation).
  std::vector<Real> drag_[4];
  /// The exact kick's factor c = φ(K h/m) h/m per slot from the last second half kick (same K,
  /// h and m as the next first kick: one expm1 per particle and step instead of two). Scratch:
  /// the first kick_nc_ slots are valid; 0 after an evaluation without a drag kick, a rebuild or
  /// set_dt(); slots beyond (inserted since) compute c. Not checkpointed (recomputed, same bits).
  std::vector<Real> kick_c_;
  std::size_t kick_nc_ = 0;
  /// Refills of drag_ (drag_gen_) and the refill kick_c_ was computed with (kick_gen_): the second
  /// kick reuses kick_c_ while they agree (K unchanged within a fluid step). Scratch, like kick_c_.
  std::uint64_t drag_gen_ = 0, kick_gen_ = ~std::uint64_t{0};
  bool drag_on_ = false;  ///< drag_ holds the drag of the last evaluation
  void first_kick_drag(Real& maxd2, const std::int32_t* act, std::size_t na);  ///< like kick_drift
  void ensure_drag_storage(std::size_t n);
  Real time_ = 0;
  long steps_ = 0, removed_ = 0, rebuilds_ = 0;
  bool need_rebuild_ = true, initialized_ = false;
  Real extra_ = 0;  ///< listed beyond r_i + r_j: δ_c,max·|break ratio| + skin
  std::int64_t probe_id_ = -1;
  int probe_wall_ = -1;
  contact::ContactOut wall_probe_out_{};
  bool wall_probe_active_ = false;
  int froze_flag_ = 0, probe_hit_flag_ = 0;  ///< set inside the force sweep (atomic writes)
  DemPhaseTimes times_;  ///< diagnostics only (not checkpointed: no effect on the state)
  /// Scratch of the adaptive team (not checkpointed: it changes the speed, never the bits).
  struct TeamChoice {
    bool adaptive = true;
    bool one = false;               ///< always one thread (LBDEM_DEM_TEAM=one)
    int size = 1;                   ///< team of the current step
    int window = 0;                 ///< team of the current window (0: none yet)
    int left = 0;                   ///< steps left in the window
    double acc = 0;                 ///< s, wall time of the window so far
    double per_step[2] = {-1, -1};  ///< s per step, one thread / full team (-1: not measured)
    long next_probe = 0, probe_every = 0;
    bool probe = false;  ///< the current window runs the slower team, to measure it again
  };
  TeamChoice team_;
  int pick_team(std::size_t n);     ///< team for this step (sets team_.size)
  void record_team(double step_s);  ///< wall time of the step just run
};

}  // namespace lbdem::dem
