// FluidSolver<L, T>: the lattice Boltzmann solver on a box of nodes (lattice units).
//
// Storage: structure of arrays, one lattice (the AA pattern, Bailey et al. 2009), each
// population a padded array with one ghost layer; rows are 64-byte aligned. Steps alternate:
// the in-place step reads each node's own slots and writes its post-collision populations
// back swapped (f*_i into slot ī; streaming stores where enabled); the pushing step pulls
// from the neighbours' swapped slots and pushes f*_i into slot i of x + c_i. Either way each
// slot is read and written by one node only, so a step moves 2·Q values per node (half the
// memory of two lattices, no write-allocate traffic). Populations are stored as f_i − w_i
// (so that single precision keeps its digits at u ~ 1e-3).
//
// A step: sweep (collide every node of the box, branch-free) → non-equilibrium-extrapolation
// inlet/outlet nodes (post-pass) → fill the ghost and solid slots that fluid nodes will pull
// next (periodic copies, bounce-back, Bouzidi) from precomputed link lists, one list per
// storage (physics.md §2.5). The bulk kernel never branches on boundaries. The arithmetic per
// cell is the same in both storages (and as with two lattices), so results are bitwise the
// same on any thread count and across a checkpoint.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "lbdem/core/real.hpp"

namespace lbdem::fluid {

/// The per-node fields the coupling writes between fluid steps (lattice units, box layout,
/// x fastest): fluid fraction ε, implicit drag coefficient kb = β/ε (force density per
/// superficial velocity) and explicit force density f (β v̄_p + non-drag reactions).
struct ExchangeFields {
  std::vector<double> eps, kb, fx, fy, fz;
  /// Σ over the collisions since the coupling last cleared them of the implicit velocity u each
  /// collision used (3 rows, lattice units): kept only while the coupling asks for it (a
  /// coupling interval over a live fluid, semi-implicit), empty otherwise. The coupling returns
  /// the implicit term's momentum Σ kb (u − u_anchor) of an interval from it.
  std::vector<double> usum[3];
  void resize(Index nbox) {
    eps.assign(nbox, 1.0);
    for (auto* v : {&kb, &fx, &fy, &fz}) v->assign(nbox, 0.0);
  }
};

/// Everything the solver needs, in lattice units (Δx = Δt = ρ0 = 1).
struct SolverSetup {
  std::array<int, 3> n{1, 1, 1};  ///< nodes per axis (z = 1 in 2D)
  std::array<bool, 3> periodic{false, false, false};
  /// Solid nodes inside the box (size n0·n1·n2, x fastest); empty: none. Nodes beyond the box
  /// on a non-periodic axis are walls (halfway bounce-back) unless the x ends are open.
  std::vector<std::uint8_t> solid;
  /// q ∈ (0, 1] of the cut link from fluid node (i,j,k) along direction dir (Bouzidi);
  /// empty: halfway bounce-back (q = 1/2) everywhere.
  std::function<double(int, int, int, int)> wall_q;
  bool bgk = false;
  double tau = 0.8;                  ///< τ (BGK) or τ⁺ (TRT)
  double magic = 3.0 / 16;           ///< TRT Λ
  std::array<double, 3> G{0, 0, 0};  ///< body acceleration (force density / ρ)
  bool force = false;                ///< Guo forcing on (G ≠ 0)
  /// Porous (Guo–Zhao) fields per node, same layout as `solid`; empty: plain kernel.
  std::vector<double> eps, lin, quad;
  /// Open x ends: velocity inlet at i = 0 and pressure outlet at i = n0−1 (NEQ extrapolation).
  bool open_x = false;
  std::vector<std::array<double, 3>> inlet_u;  ///< per (j,k) of the inlet layer, j fastest
  double rho_out = 1;
  bool nontemporal = true;  ///< streaming stores in the sweep (when compiled with AVX)
  /// Coupled (two-way) sweep: the coupling's fields, read at every step; null: not coupled.
  std::shared_ptr<ExchangeFields> exchange;  ///< read; the sweep adds to usum
};

/// Type-erased interface so the module and the bench can hold any instantiation.
class Solver {
 public:
  virtual ~Solver() = default;
  /// Set the state to equilibrium with ρ, u given per node by init(i, j, k, rho, u).
  virtual void initialize(const std::function<void(int, int, int, double&, double*)>& init) = 0;
  virtual void step() = 0;
  virtual const SolverSetup& setup() const = 0;
  virtual bool fluid(int i, int j, int k) const = 0;
  /// Density and velocity at every node of the box (x fastest; u has 3 per node), as the next
  /// collision will see them; solid nodes get ρ = 1, u = 0.
  virtual void macroscopic(std::vector<double>& rho, std::vector<double>& u) const = 0;
  /// Σ ρ over fluid nodes (fixed summation order).
  virtual double mass() const = 0;
  /// Σ_nodes Σ_i f_i c_i over fluid nodes (the conserved lattice momentum, before the half-force
  /// shift; fixed summation order).
  virtual std::array<double, 3> momentum() const = 0;
  /// Number of fluid nodes.
  virtual Index fluid_nodes() const = 0;
  virtual double memory_bytes() const = 0;
  /// Watchdog scan of the current state (post-collision ρ and j/ρ), first bad node in
  /// fixed (x-fastest) order: NaN/Inf, |ρ − 1| > rho_bound or |u| > u_bound.
  struct Health {
    bool ok = true;
    int i = 0, j = 0, k = 0;
    double rho = 1, u = 0;
  };
  virtual Health health(double rho_bound, double u_bound) const = 0;
  /// Checkpoint: the current populations f_i − w_i at every box node, Q arrays of n0·n1·n2
  /// values (x fastest), as double (single precision converts exactly both ways). The ghost
  /// and solid slots are not state: load_populations() refills them from the box nodes, as
  /// every step does, so the next step is bitwise the same as in the uninterrupted run.
  virtual void save_populations(std::vector<double>& f) const = 0;
  /// Throws std::invalid_argument when f has another length than save_populations() writes.
  virtual void load_populations(const std::vector<double>& f) = 0;
  /// A bitwise fingerprint of the populations (FNV-1a over fluid nodes) for determinism tests.
  virtual std::uint64_t fingerprint() const = 0;
};

/// Build the solver for lattice L with populations stored as T (double or float).
template <class L, class T>
std::unique_ptr<Solver> make_solver(SolverSetup setup);

}  // namespace lbdem::fluid
