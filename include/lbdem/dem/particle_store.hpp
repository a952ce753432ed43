// Particle store: structure of arrays (physics.md §4.1). Index i is the storage slot (changes at
// every neighbour rebuild, when particles are sorted by cell); `id` is the permanent identity.
#pragma once
#include <cstdint>
#include <vector>

#include "lbdem/core/real.hpp"

namespace lbdem::dem {

/// Per-particle flags.
enum ParticleFlag : std::uint8_t {
  kFrozen = 1,  ///< stopped for good (freeze wall or deck): not integrated, still a contact partner
  kDriven =
      2,  ///< moves at its prescribed velocity, ignores forces (validation: displacement control)
  kRemove = 4,  ///< leaves at the next rebuild (open end)
};

/// Contact history of one contact (pair or particle-wall), physics.md §4.3-4.5.
struct ContactHistory {
  Real a = 0;               ///< contact radius of the last step (Newton warm start), m
  Real xs[3] = {0, 0, 0};   ///< sliding spring displacement ξ_s (of i relative to j), m
  Real xr[3] = {0, 0, 0};   ///< rolling displacement ξ_R, m
  Real xt = 0;              ///< twisting angle ξ_T, rad
  std::uint8_t active = 0;  ///< JKR contact exists (hysteresis flag)
  /// N, the second half of the onset's displacement dipole, owed by the next evaluation
  /// (docs/dem.md, "Contact events"); 0 otherwise. A float in the struct's padding.
  float pending = 0;
};
static_assert(sizeof(ContactHistory) == 72, "ContactHistory: pending must stay in the padding");

struct ParticleStore {
  std::vector<Real> x, y, z;     ///< m, position
  std::vector<Real> vx, vy, vz;  ///< m/s, velocity
  std::vector<Real> wx, wy, wz;  ///< rad/s, angular velocity
  /// m/s, velocity at the start of the current step: written by the first half kick, read by
  /// the dashpot's predictor 2v^{n+1/2} - v^n (docs/dem.md); meaningful within a step only.
  std::vector<Real> v0x, v0y, v0z;
  std::vector<Real> fx, fy, fz;  ///< N, force of the current step
  std::vector<Real> tx, ty, tz;  ///< N m, torque of the current step
  std::vector<Real> r;           ///< m, radius
  std::vector<Real> m, inv_m;    ///< kg, mass and its inverse
  std::vector<Real> inv_I;       ///< 1/(kg m²), inverse moment of inertia (2/5 m r², sphere)
  std::vector<std::int64_t> id;  ///< permanent identity (contact history key)
  std::vector<std::uint8_t> flags;
  std::vector<std::int32_t> aggregate;    ///< aggregate id slot (-1: not computed)
  std::vector<Real> xb, yb, zb;           ///< position at the last neighbour build (skin check)
  int n_walls = 0;                        ///< wall-history slots per particle
  std::vector<ContactHistory> wall_hist;  ///< n_walls per particle, [i * n_walls + w]

  // Drag accumulators for the fluid coupling (physics.md §5.1, §5.7), summed over the half kicks
  // since DemSolver::clear_drag_accumulators(). Allocated (size() each) only while
  // `drag_accumulators` is set (the solver has a drag hook), empty otherwise; they follow the
  // particle through permute(), and add() starts a particle at zero.
  std::vector<Real> jx, jy, jz;  ///< N s, drag impulse received, ∫K (u − v) dt
  std::vector<Real> kdt;         ///< kg, ∫K dt
  bool drag_accumulators = false;

  /// Allocate (zeroed, size()) or free the drag accumulators.
  void set_drag_accumulators(bool on);
  /// Zero the drag accumulators (no-op when not allocated).
  void clear_drag_accumulators();

  std::size_t size() const { return x.size(); }

  /// Append a particle (velocities in m/s, angular velocity zero). Returns its slot.
  std::size_t add(std::int64_t pid, Real px, Real py, Real pz, Real pvx, Real pvy, Real pvz,
                  Real radius, Real density, std::uint8_t f = 0);

  /// Reorder every per-particle array: new slot k holds old slot perm[k]. `perm` may be
  /// shorter than size() (the particles not listed are dropped).
  void permute(const std::vector<std::int32_t>& perm);

  /// Bytes held per particle (memory estimate).
  std::size_t bytes_per_particle() const;
};

}  // namespace lbdem::dem
