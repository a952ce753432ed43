// Aggregates (physics.md §7): the connected components of the active-contact graph, with their
// members listed in ascending vertex order and whether each touches the wall. The analysis
// numbers the particles by ascending id (vertex k = k-th smallest id), so component c's label
// (its smallest particle id) is the id of its first member, and components are numbered in
// ascending label order: everything below is independent of the storage order of the
// particles and of the edges. Pure: no deck, no I/O.
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include "lbdem/analysis/kernels/union_find.hpp"

namespace lbdem::analysis {

struct Aggregates {
  std::vector<std::int32_t> comp;    ///< per vertex: its component
  std::vector<std::int32_t> first;   ///< CSR: members of c are member[first[c] .. first[c+1])
  std::vector<std::int32_t> member;  ///< vertices, ascending within each component
  std::vector<std::uint8_t> wall;    ///< per component: contains a wall vertex
  std::size_t count() const { return first.empty() ? 0 : first.size() - 1; }
  std::int32_t size(std::size_t c) const { return first[c + 1] - first[c]; }
};

/// Components of the n vertices joined by `edges` (pairs of vertex indices); wall[v] != 0 marks a
/// vertex attached to the wall (frozen, or an active wall contact). Components are numbered by
/// their smallest vertex. `uf` is scratch.
template <class Edges>
void find_aggregates(std::size_t n, const Edges& edges, const std::uint8_t* wall, UnionFind& uf,
                     Aggregates& out) {
  uf.reset(n);
  for (const auto& e : edges)
    uf.unite(static_cast<std::int32_t>(e[0]), static_cast<std::int32_t>(e[1]));
  // Number the components in order of their smallest vertex: root → component via `member`
  // (used as scratch here, then overwritten by the CSR fill).
  out.comp.resize(n);
  out.member.assign(n, -1);
  std::int32_t nc = 0;
  for (std::size_t v = 0; v < n; ++v) {
    const auto r = static_cast<std::size_t>(uf.find(static_cast<std::int32_t>(v)));
    if (out.member[r] < 0) out.member[r] = nc++;
    out.comp[v] = out.member[r];
  }
  out.first.assign(static_cast<std::size_t>(nc) + 1, 0);
  out.wall.assign(static_cast<std::size_t>(nc), 0);
  for (std::size_t v = 0; v < n; ++v) {
    const auto c = static_cast<std::size_t>(out.comp[v]);
    ++out.first[c + 1];
    if (wall[v]) out.wall[c] = 1;
  }
  for (std::size_t c = 0; c < static_cast<std::size_t>(nc); ++c) out.first[c + 1] += out.first[c];
  // Counting sort, stable: members ascending within each component.
  std::vector<std::int32_t>& fill = out.member;
  std::vector<std::int32_t> next(out.first.begin(), out.first.end() - 1);
  for (std::size_t v = 0; v < n; ++v)
    fill[static_cast<std::size_t>(next[static_cast<std::size_t>(out.comp[v])]++)] =
        static_cast<std::int32_t>(v);
}

/// The numbers of one aggregates.csv row (docs/analysis.md). An "aggregate" has ≥ 2 particles;
/// a wall component is one with a wall vertex.
struct AggregateStats {
  long aggregates = 0;       ///< components of size ≥ 2
  long free_aggregates = 0;  ///< of those, without a wall vertex
  long wall_aggregates = 0;  ///< of those, with a wall vertex
  long wall_particles = 0;   ///< particles in wall components of any size (deposit)
  long largest_free = 0;     ///< largest component without a wall vertex (1: only singlets)
  double mean_free = 0;      ///< mean size of the free aggregates (size ≥ 2); 0 when none
  long singlets = 0;         ///< free components of size 1
};

inline AggregateStats aggregate_stats(const Aggregates& a) {
  AggregateStats s;
  long free_members = 0;
  for (std::size_t c = 0; c < a.count(); ++c) {
    const long sz = a.size(c);
    if (a.wall[c]) {
      s.wall_particles += sz;
      if (sz >= 2) ++s.aggregates, ++s.wall_aggregates;
      continue;
    }
    s.largest_free = std::max(s.largest_free, sz);
    if (sz == 1) {
      ++s.singlets;
    } else {
      ++s.aggregates, ++s.free_aggregates;
      free_members += sz;
    }
  }
  s.mean_free = s.free_aggregates ? double(free_members) / double(s.free_aggregates) : 0.0;
  return s;
}

}  // namespace lbdem::analysis
