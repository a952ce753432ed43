#include "lbdem/dem/neighbors/neighbor_list.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace lbdem::dem {

void NeighborList::configure(int dimension, std::array<Real, 3> lo, std::array<Real, 3> hi,
                             std::array<bool, 3> periodic, Real cut) {
  dim_ = dimension;
  periodic_ = periodic;
  for (int a = 0; a < 3; ++a) {
    len_[a] = hi[a] - lo[a];
    if (a >= dim_) {
      nc_[a] = 1, glo_[a] = lo[a] - 1, edge_[a] = 2 + len_[a];
      periodic_[a] = false;
      continue;
    }
    if (periodic_[a]) {
      nc_[a] = static_cast<int>(std::floor(len_[a] / cut));
      if (nc_[a] < 3)
        throw std::invalid_argument(
            "periodic axis " + std::string(1, char('x' + a)) + " is " + std::to_string(len_[a]) +
            " m long: at least 3 neighbour cells of " + std::to_string(cut) +
            " m are needed (lengthen it or shrink the particles/skin)");
      glo_[a] = lo[a];
      edge_[a] = len_[a] / nc_[a];
    } else {
      // Non-periodic: one cell of margin on each side (wall overlap, particles about to leave).
      const Real ext = len_[a] + 2 * cut;
      nc_[a] = std::max(1, static_cast<int>(std::floor(ext / cut)));
      glo_[a] = lo[a] - cut;
      edge_[a] = ext / nc_[a];
    }
  }
  // Guard against pathological grids (huge domain, tiny particles): cap the cell count.
  const double ncell = double(nc_[0]) * nc_[1] * nc_[2];
  if (ncell > 2e8) throw std::invalid_argument("neighbour grid would need more than 2e8 cells");
  cell_start_.assign(static_cast<std::size_t>(ncell) + 1, 0);
  // Half stencil: offsets lexicographically after (0,0,0) (z major).
  stencil_.clear();
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (dim_ == 2 && dz != 0) continue;
        const bool after = dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx > 0)));
        if (after) stencil_.push_back({dx, dy, dz});
      }
  stencil_delta_.clear();
  for (const auto& o : stencil_) stencil_delta_.push_back(o[0] + nc_[0] * (o[1] + nc_[1] * o[2]));
  for (int c = 0; c < 27; ++c) {
    const int k[3] = {c % 3 - 1, (c / 3) % 3 - 1, c / 9 - 1};
    shift[c] = V3{k[0] * len_[0], k[1] * len_[1], dim_ == 3 ? k[2] * len_[2] : 0.0};
  }
}

int NeighborList::cell_index(Real x, Real y, Real z) const {
  const Real c[3] = {x, y, z};
  int idx[3];
  for (int a = 0; a < 3; ++a) {
    int k = static_cast<int>(std::floor((c[a] - glo_[a]) / edge_[a]));
    idx[a] = std::clamp(k, 0, nc_[a] - 1);
  }
  return idx[0] + nc_[0] * (idx[1] + nc_[1] * idx[2]);
}

void NeighborList::sort_order(const ParticleStore& p, std::vector<std::int32_t>& perm) {
  const std::size_t n = p.size();
  cell_of_.resize(n);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) cell_of_[i] = cell_index(p.x[i], p.y[i], p.z[i]);
  std::fill(cell_start_.begin(), cell_start_.end(), 0);
  for (std::size_t i = 0; i < n; ++i)
    if (!(p.flags[i] & kRemove)) ++cell_start_[static_cast<std::size_t>(cell_of_[i]) + 1];
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  perm.resize(static_cast<std::size_t>(cell_start_.back()));
  auto& fill = fill_;
  fill.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    if (!(p.flags[i] & kRemove))
      perm[static_cast<std::size_t>(fill[cell_of_[i]]++)] = static_cast<std::int32_t>(i);
  // cell_of_ for the sorted store.
  std::vector<std::int32_t> sorted_cell(perm.size());
  for (std::size_t k = 0; k < perm.size(); ++k)
    sorted_cell[k] = cell_of_[static_cast<std::size_t>(perm[k])];
  cell_of_.swap(sorted_cell);
}

void NeighborList::build(const ParticleStore& p, Real extra) {
  const std::size_t n = p.size();
  const int nt = omp_get_max_threads();
  if (static_cast<int>(tj_.size()) < nt) tj_.resize(nt), tc_.resize(nt);
  count_.assign(n + 1, 0);
  const Real* X = p.x.data();
  const Real* Y = p.y.data();
  const Real* Z = p.z.data();
  const Real* R = p.r.data();
  int used_threads = 1;
#pragma omp parallel if (n >= kParallelMin)
  {
    const int t = omp_get_thread_num(), T = omp_get_num_threads();
#pragma omp single
    used_threads = T;
    const std::size_t i0 = n * t / T, i1 = n * (t + 1) / T;
    auto& bj = tj_[t];
    auto& bc = tc_[t];
    bj.clear();
    bc.clear();
    // Neighbour cells (index + image code) of the current cell, recomputed only when the
    // cell changes (particles are sorted by cell).
    int cur = -1, nnb = 0;
    int nb_cell[13];
    std::uint8_t nb_code[13];
    for (std::size_t i = i0; i < i1; ++i) {
      const int c = cell_of_[i];
      if (c != cur) {
        cur = c;
        nnb = 0;
        const int cx = c % nc_[0], cy = (c / nc_[0]) % nc_[1], cz = c / (nc_[0] * nc_[1]);
        const bool interior = cx > 0 && cx < nc_[0] - 1 && cy > 0 && cy < nc_[1] - 1 &&
                              (dim_ == 2 || (cz > 0 && cz < nc_[2] - 1));
        // Interior cells: neighbours at fixed linear offsets, no wrap, no image shift.
        for (std::size_t m = 0; interior && m < stencil_.size(); ++m) {
          const int nb = c + stencil_delta_[m];
          if (cell_start_[nb] == cell_start_[nb + 1]) continue;
          nb_cell[nnb] = nb;
          nb_code[nnb] = 13;
          ++nnb;
        }
        for (const auto& o : stencil_) {
          if (interior) break;
          int q[3] = {cx + o[0], cy + o[1], cz + o[2]};
          int k[3] = {0, 0, 0};
          bool skip = false;
          for (int a = 0; a < 3; ++a) {
            if (q[a] < 0 || q[a] >= nc_[a]) {
              if (!periodic_[a]) {
                skip = true;
                break;
              }
              k[a] = q[a] < 0 ? -1 : 1;
              q[a] -= k[a] * nc_[a];
            }
          }
          if (skip) continue;
          const int nb = q[0] + nc_[0] * (q[1] + nc_[1] * q[2]);
          if (cell_start_[nb] == cell_start_[nb + 1]) continue;  // empty
          nb_cell[nnb] = nb;
          nb_code[nnb] = static_cast<std::uint8_t>((k[0] + 1) + 3 * (k[1] + 1) + 9 * (k[2] + 1));
          ++nnb;
        }
      }
      const Real xi = X[i], yi = Y[i], zi = Z[i], ri = R[i] + extra;
      std::int64_t cnt = 0;
      // Same cell: j > i.
      for (std::int32_t j = static_cast<std::int32_t>(i) + 1; j < cell_start_[c + 1]; ++j) {
        const Real dx = X[j] - xi, dy = Y[j] - yi, dz = Z[j] - zi, rc = ri + R[j];
        if (dx * dx + dy * dy + dz * dz < rc * rc) bj.push_back(j), bc.push_back(13), ++cnt;
      }
      for (int m = 0; m < nnb; ++m) {
        const int code = nb_code[m];
        const V3 s = shift[code];
        const int nb = nb_cell[m];
        for (std::int32_t j = cell_start_[nb]; j < cell_start_[nb + 1]; ++j) {
          const Real dx = X[j] + s.x - xi, dy = Y[j] + s.y - yi, dz = Z[j] + s.z - zi,
                     rc = ri + R[j];
          if (dx * dx + dy * dy + dz * dz < rc * rc)
            bj.push_back(j), bc.push_back(static_cast<std::uint8_t>(code)), ++cnt;
        }
      }
      count_[i + 1] = cnt;
    }
  }
  first.resize(n + 1);
  first[0] = 0;
  for (std::size_t i = 0; i < n; ++i) first[i + 1] = first[i] + count_[i + 1];
  const std::size_t np = static_cast<std::size_t>(first[n]);
  pi.resize(np), pj.resize(np), shift_code.resize(np);
#pragma omp parallel num_threads(used_threads)
  {
    const int t = omp_get_thread_num(), T = omp_get_num_threads();
    const std::size_t i0 = n * t / T, i1 = n * (t + 1) / T;
    std::size_t k = static_cast<std::size_t>(first[i0]);
    const auto& bj = tj_[t];
    const auto& bc = tc_[t];
    std::size_t b = 0;
    for (std::size_t i = i0; i < i1; ++i)
      for (std::int64_t c = 0; c < count_[i + 1]; ++c, ++k, ++b) {
        pi[k] = static_cast<std::int32_t>(i);
        pj[k] = bj[b];
        shift_code[k] = bc[b];
      }
  }
  // Gather CSR for the second particle (stable: pair order).
  in_first.assign(n + 1, 0);
  for (std::size_t k = 0; k < np; ++k) ++in_first[static_cast<std::size_t>(pj[k]) + 1];
  for (std::size_t i = 0; i < n; ++i) in_first[i + 1] += in_first[i];
  in_pair.resize(np);
  count_.assign(in_first.begin(), in_first.end() - 1);
  for (std::size_t k = 0; k < np; ++k)
    in_pair[static_cast<std::size_t>(count_[static_cast<std::size_t>(pj[k])]++)] =
        static_cast<std::int32_t>(k);
}

}  // namespace lbdem::dem
