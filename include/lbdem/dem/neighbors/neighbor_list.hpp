// Linked cells + Verlet skin (physics.md §4.8): a half neighbour list of candidate pairs built
// over a cell grid (edge ≥ d_max + δ_c,max + skin), in a fixed order (by first particle, then
// stencil order), so the contact array and the per-particle gather are thread-independent
// (§4.9). Periodic axes wrap; each pair carries the image shift of its second particle.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "lbdem/dem/particle_store.hpp"
#include "lbdem/dem/vec3.hpp"

namespace lbdem::io {
class State;
}

namespace lbdem::dem {

/// Loops shorter than this run on one thread: below it the fork/join and barrier cost more
/// than the work (and an oversubscribed machine makes spinning barriers very slow). Results
/// are bitwise the same either way (fixed summation order).
inline constexpr std::size_t kParallelMin = 4096;

class NeighborList {
 public:
  /// lo/hi: particle domain; cut: largest pair distance to list (r_i + r_j + δ_c + skin
  /// bound). Throws std::invalid_argument if a periodic axis is shorter than 3 cells.
  void configure(int dimension, std::array<Real, 3> lo, std::array<Real, 3> hi,
                 std::array<bool, 3> periodic, Real cut);

  /// Cell index of every particle and the stable counting-sort order by cell (slots of
  /// particles flagged kRemove are left out). Call, permute the store, then build().
  void sort_order(const ParticleStore& p, std::vector<std::int32_t>& perm);

  /// Build the pair list for a store already sorted by cell (after sort_order + permute).
  /// A pair (i, j) is listed when |x_i - x_j| < r_i + r_j + extra.
  void build(const ParticleStore& p, Real extra);

  // Result: pairs grouped by first particle: pairs of i are [first[i], first[i+1]).
  std::vector<std::int32_t> pi, pj;
  std::vector<std::uint8_t> shift_code;  ///< image shift of j: (kx+1) + 3(ky+1) + 9(kz+1)
  std::vector<std::int64_t> first;       ///< size N + 1
  /// Gather of the second particle: pairs where j is second: in_pair[in_first[j]..in_first[j+1]).
  std::vector<std::int64_t> in_first;
  std::vector<std::int32_t> in_pair;
  std::array<V3, 27> shift{};  ///< shift vector per code, m
  /// Checkpoint: the pair list and the gather CSR (the cell arrays are rebuilt by the next
  /// sort_order()). load() checks the lengths against n particles; throws io::StateError.
  void save(io::State& s, const std::string& prefix) const;
  void load(const io::State& s, const std::string& prefix, std::size_t n);
  std::size_t cells() const { return cell_start_.size() ? cell_start_.size() - 1 : 0; }
  Real cell_edge(int a) const { return edge_[a]; }

 private:
  int dim_ = 3;
  std::array<Real, 3> glo_{}, edge_{}, len_{};
  std::array<int, 3> nc_{1, 1, 1};
  std::array<bool, 3> periodic_{};
  std::vector<std::int32_t> cell_of_, cell_start_;
  std::vector<std::array<int, 3>> stencil_;
  std::vector<int> stencil_delta_;  // linear cell offsets of the stencil (interior cells)
  std::vector<std::vector<std::int32_t>> tj_;  // per-thread buffers (kept: no allocation)
  std::vector<std::vector<std::uint8_t>> tc_;
  std::vector<std::int64_t> count_;
  std::vector<std::int32_t> fill_;
  int cell_index(Real x, Real y, Real z) const;
};

}  // namespace lbdem::dem
