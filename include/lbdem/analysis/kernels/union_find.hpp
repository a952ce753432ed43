// Connected components of a contact graph (physics.md §7): union–find with path halving and union
// by size, O(N α(N)); every component is labelled by the smallest key of its members (the
// particle id), so labels do not depend on the order of the edges or of the vertices. The one
// implementation behind DemSolver::aggregate_labels() (.vtp output) and the analysis module.
// Pure: no deck, no I/O; the caller owns the scratch so a time loop does not allocate.
#pragma once
#include <array>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

namespace lbdem::analysis {

class UnionFind {
 public:
  /// n singletons.
  void reset(std::size_t n) {
    parent_.resize(n);
    size_.assign(n, 1);
    std::iota(parent_.begin(), parent_.end(), std::int32_t{0});
  }
  std::size_t size() const { return parent_.size(); }

  /// Root of a's component (path halving: every visited vertex skips to its grandparent).
  std::int32_t find(std::int32_t a) {
    auto* p = parent_.data();
    while (p[a] != a) {
      p[a] = p[p[a]];
      a = p[a];
    }
    return a;
  }
  /// Join the components of a and b (the smaller under the larger; ties: under the lower root
  /// index, so the result is fixed by the input). Returns false if they were one already.
  bool unite(std::int32_t a, std::int32_t b) {
    a = find(a), b = find(b);
    if (a == b) return false;
    const auto sa = size_[static_cast<std::size_t>(a)], sb = size_[static_cast<std::size_t>(b)];
    if (sa < sb || (sa == sb && b < a)) std::swap(a, b);
    parent_[static_cast<std::size_t>(b)] = a;
    size_[static_cast<std::size_t>(a)] = sa + sb;
    return true;
  }
  /// Number of vertices in a's component.
  std::int32_t component_size(std::int32_t a) { return size_[static_cast<std::size_t>(find(a))]; }

 private:
  std::vector<std::int32_t> parent_, size_;
};

/// For every vertex i < n, the smallest key[j] over the vertices j of its component, where the
/// components are those of the undirected edges (a, b) (vertex indices; self-loops and repeated
/// edges are harmless). `key` has n entries; `uf` and `min_key` are scratch.
template <class Key, class Edges>
void component_min_labels(std::size_t n, const Edges& edges, const Key* key, UnionFind& uf,
                          std::vector<Key>& min_key, Key* label) {
  uf.reset(n);
  for (const auto& e : edges)
    uf.unite(static_cast<std::int32_t>(e[0]), static_cast<std::int32_t>(e[1]));
  min_key.assign(key, key + n);  // root's entry becomes the minimum of its component
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<std::size_t>(uf.find(static_cast<std::int32_t>(i)));
    if (key[i] < min_key[r]) min_key[r] = key[i];
  }
  for (std::size_t i = 0; i < n; ++i)
    label[i] = min_key[static_cast<std::size_t>(uf.find(static_cast<std::int32_t>(i)))];
}

}  // namespace lbdem::analysis
