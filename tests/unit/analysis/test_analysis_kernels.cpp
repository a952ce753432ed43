// The analysis kernels on scripted configurations (no solver): union-find labels, aggregates and
// their statistics, plane crossings (forward/backward, merges at a plane, wall-attached
// aggregates, size classes, periodic x, new members) and the profile bins (physics.md §7).
// Positions in the crossing tests are multiples of 2^-8, so every centre of mass below is exact
// in binary and each test can state the exact answer.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>
#include <queue>
#include <vector>

#include "lbdem/analysis/kernels/aggregates.hpp"
#include "lbdem/analysis/kernels/crossings.hpp"
#include "lbdem/analysis/kernels/profile_bins.hpp"
#include "lbdem/analysis/kernels/union_find.hpp"

using namespace lbdem::analysis;

namespace {

using Edge = std::array<std::int32_t, 2>;

/// Deterministic uniform numbers in [0, 1) (splitmix64).
struct Rng {
  std::uint64_t s;
  double uniform() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(uniform() * double(n)); }
};

/// Reference labels by breadth-first search (an independent algorithm): smallest key per
/// component.
std::vector<std::int64_t> bfs_labels(std::size_t n, const std::vector<Edge>& edges,
                                     const std::vector<std::int64_t>& key) {
  std::vector<std::vector<std::int32_t>> adj(n);
  for (const Edge& e : edges) adj[e[0]].push_back(e[1]), adj[e[1]].push_back(e[0]);
  std::vector<std::int64_t> label(n, -1);
  for (std::size_t s = 0; s < n; ++s) {
    if (label[s] >= 0) continue;
    std::vector<std::int32_t> comp;
    std::queue<std::int32_t> q;
    q.push(static_cast<std::int32_t>(s));
    label[s] = 0;
    while (!q.empty()) {
      const auto v = q.front();
      q.pop();
      comp.push_back(v);
      for (auto w : adj[v])
        if (label[w] < 0) label[w] = 0, q.push(w);
    }
    std::int64_t mn = key[comp[0]];
    for (auto v : comp) mn = std::min(mn, key[v]);
    for (auto v : comp) label[v] = mn;
  }
  return label;
}

TEST(AnalysisUnionFind, LabelsAreSmallestKeyAndIndependentOfEdgeOrder) {
  // 2000 vertices, 1500 random edges (a forest of many small trees and a few cycles: sizes
  // from 1 to a few hundred), keys a random permutation of ids 1000… (labels must be keys).
  Rng rng{42};
  const std::size_t n = 2000;
  std::vector<std::int64_t> key(n);
  std::iota(key.begin(), key.end(), 1000);
  for (std::size_t i = n - 1; i > 0; --i) std::swap(key[i], key[rng.below(i + 1)]);
  std::vector<Edge> edges;
  for (int e = 0; e < 1500; ++e)
    edges.push_back(
        {static_cast<std::int32_t>(rng.below(n)), static_cast<std::int32_t>(rng.below(n))});
  const auto ref = bfs_labels(n, edges, key);
  UnionFind uf;
  std::vector<std::int64_t> scratch, a(n), b(n), c(n);
  component_min_labels(n, edges, key.data(), uf, scratch, a.data());
  std::vector<Edge> rev(edges.rbegin(), edges.rend());
  for (Edge& e : rev) std::swap(e[0], e[1]);  // reversed order and orientation
  component_min_labels(n, rev, key.data(), uf, scratch, b.data());
  std::vector<Edge> shuf = edges;
  for (std::size_t i = shuf.size() - 1; i > 0; --i) std::swap(shuf[i], shuf[rng.below(i + 1)]);
  component_min_labels(n, shuf, key.data(), uf, scratch, c.data());
  EXPECT_EQ(a, ref);
  EXPECT_EQ(b, ref);
  EXPECT_EQ(c, ref);
  // the size bookkeeping of union by size: the component sizes match the reference
  std::vector<long> ref_size(n + 1000 + n, 0);
  for (auto l : ref) ++ref_size[static_cast<std::size_t>(l)];
  for (std::size_t v = 0; v < n; ++v)
    EXPECT_EQ(uf.component_size(static_cast<std::int32_t>(v)),
              ref_size[static_cast<std::size_t>(ref[v])]);
}

TEST(AnalysisAggregates, ComponentsMembersWallsAndStatistics) {
  // 10 vertices: {0,3,5} free, {1,2} with wall vertex 2, {4} free singlet, {6} a frozen singlet,
  // {7,8,9} free (a cycle: the extra edge changes nothing).
  const std::vector<Edge> edges = {{5, 3}, {0, 5}, {2, 1}, {9, 8}, {7, 8}, {7, 9}};
  std::vector<std::uint8_t> wall(10, 0);
  wall[2] = wall[6] = 1;
  UnionFind uf;
  Aggregates a;
  find_aggregates(10, edges, wall.data(), uf, a);
  ASSERT_EQ(a.count(), 5u);
  // numbered by smallest vertex: {0,3,5}, {1,2}, {4}, {6}, {7,8,9}
  const std::vector<std::vector<std::int32_t>> want = {{0, 3, 5}, {1, 2}, {4}, {6}, {7, 8, 9}};
  const std::vector<std::uint8_t> want_wall = {0, 1, 0, 1, 0};
  for (std::size_t c = 0; c < a.count(); ++c) {
    std::vector<std::int32_t> m(a.member.begin() + a.first[c], a.member.begin() + a.first[c + 1]);
    EXPECT_EQ(m, want[c]) << "component " << c;
    EXPECT_EQ(a.wall[c], want_wall[c]) << "component " << c;
    for (auto v : m) EXPECT_EQ(a.comp[static_cast<std::size_t>(v)], static_cast<std::int32_t>(c));
  }
  const AggregateStats s = aggregate_stats(a);
  EXPECT_EQ(s.aggregates, 3);
  EXPECT_EQ(s.free_aggregates, 2);
  EXPECT_EQ(s.wall_aggregates, 1);
  EXPECT_EQ(s.wall_particles, 3);  // {1,2} and the frozen singlet 6
  EXPECT_EQ(s.largest_free, 3);
  EXPECT_DOUBLE_EQ(s.mean_free, 3.0);
  EXPECT_EQ(s.singlets, 1);
}

/// A scripted scene for the crossing counter: particles with ids, masses, positions, edges and
/// wall flags per step.
struct Script {
  CrossingCounter counter;
  UnionFind uf;
  Aggregates agg;
  explicit Script(std::vector<double> planes, int classes = 20, bool periodic = false,
                  double length = 0) {
    CrossingConfig c;
    c.planes = std::move(planes);
    c.classes = classes;
    c.periodic = periodic;
    c.length = length;
    counter.configure(c);
  }
  void step(const std::vector<std::int64_t>& id, const std::vector<double>& x,
            const std::vector<double>& m, const std::vector<Edge>& edges,
            std::vector<std::uint8_t> wall = {}) {
    if (wall.empty()) wall.assign(id.size(), 0);
    find_aggregates(id.size(), edges, wall.data(), uf, agg);
    counter.update(id.size(), id.data(), x.data(), m.data(), agg, true);
  }
  std::int64_t count(std::size_t plane, int size) const {
    return counter.counts().count[plane * 20 + static_cast<std::size_t>(counter.size_class(size))];
  }
};

constexpr double kQ = 1.0 / 256;  // position quantum

TEST(AnalysisCrossings, ForwardBackForwardNetsOneWithOneBackward) {
  // Three particles (masses 1, 1, 4) joined in a chain, plane at x = 1. The centre of mass is
  // X = x0 + (0·1 + 2q·1 + 4q·4)/6 = x0 + 3q with members at x0, x0 + 2q, x0 + 4q: it crosses
  // although the plain mean x0 + 2q would not at the second step (mass weighting matters).
  Script s({1.0});
  const std::vector<std::int64_t> id = {10, 11, 12};
  const std::vector<double> m = {1, 1, 4};
  const std::vector<Edge> e = {{0, 1}, {1, 2}};
  auto at = [&](double x0) { return std::vector<double>{x0, x0 + 2 * kQ, x0 + 4 * kQ}; };
  for (double X : {1 - 8 * kQ, 1 - 4 * kQ, 1 + 0 * kQ, 1 - 1 * kQ, 1 + 2 * kQ, 1 + 6 * kQ})
    s.step(id, at(X - 3 * kQ), m, e);
  // X: 1-8q, 1-4q, 1 (forward: X_prev < 1 ≤ X_now), 1-q (backward), 1+2q (forward), 1+6q
  EXPECT_EQ(s.count(0, 3), 1);
  const auto& c = s.counter.counts();
  EXPECT_EQ(c.backward[static_cast<std::size_t>(s.counter.size_class(3))], 1);
  EXPECT_EQ(c.particles[static_cast<std::size_t>(s.counter.size_class(3))], 3);
  EXPECT_EQ(c.ambiguous[static_cast<std::size_t>(s.counter.size_class(3))], 0);
  EXPECT_EQ(c.skipped_new, 0);
}

TEST(AnalysisCrossings, MergeExactlyOnAPlaneIsAmbiguousNotDoubleCounted) {
  // Singlets A (id 0) and B (id 1), equal masses, plane at x = 1. B crosses alone (counted,
  // size 1); then A touches B with A before and B after the plane: the merged pair's centre of
  // mass goes from X_prev = 1 − 5q/2 (the pair's old positions) to X_now = 1: it "crosses" —
  // counting it would count B a second time. The merge straddles the plane: ambiguous, no count.
  Script s({1.0});
  const std::vector<std::int64_t> id = {0, 1};
  const std::vector<double> m = {1, 1};
  s.step(id, {1 - 8 * kQ, 1 - 1 * kQ}, m, {});
  s.step(id, {1 - 6 * kQ, 1 + 1 * kQ}, m, {});        // B crosses: size 1
  s.step(id, {1 - 3 * kQ, 1 + 3 * kQ}, m, {{0, 1}});  // contact: pair COM 1 − 5q/2 → 1
  s.step(id, {1 - 1 * kQ, 1 + 5 * kQ}, m, {{0, 1}});  // pair moves on: X_prev = 1, no crossing
  EXPECT_EQ(s.count(0, 1), 1);
  EXPECT_EQ(s.count(0, 2), 0);
  const auto& c = s.counter.counts();
  EXPECT_EQ(c.ambiguous[static_cast<std::size_t>(s.counter.size_class(2))], 1);
  EXPECT_EQ(c.ambiguous[static_cast<std::size_t>(s.counter.size_class(1))], 0);
  long long total = 0;
  for (auto v : c.particles) total += v;
  EXPECT_EQ(total, 1) << "B counted once, A's passage is the ambiguous loss";
  // Control: the same merge well before the plane is not ambiguous, and the pair is counted
  // once as a size-2 aggregate when it crosses later.
  Script t({1.0});
  t.step(id, {1 - 40 * kQ, 1 - 37 * kQ}, m, {});
  t.step(id, {1 - 20 * kQ, 1 - 18 * kQ}, m, {{0, 1}});
  t.step(id, {1 - 2 * kQ, 1 + 0 * kQ}, m, {{0, 1}});  // X: 1 − 19q → 1 − q: no crossing yet
  t.step(id, {1 - 1 * kQ, 1 + 3 * kQ}, m, {{0, 1}});  // X = 1 + q: counted
  EXPECT_EQ(t.count(0, 2), 1);
  EXPECT_EQ(t.count(0, 1), 0);
  for (auto v : t.counter.counts().ambiguous) EXPECT_EQ(v, 0);
}

TEST(AnalysisCrossings, SplitAtAPlaneIsAmbiguous) {
  // A pair whose centre of mass is before the plane breaks up with its leading member already
  // past it: the fragment's previous position is after the plane, its old aggregate's centre
  // before — ambiguous for the fragment; the trailing fragment is not (both sides before).
  Script s({1.0});
  const std::vector<std::int64_t> id = {0, 1};
  const std::vector<double> m = {1, 1};
  s.step(id, {1 - 6 * kQ, 1 + 2 * kQ}, m, {{0, 1}});  // COM 1 − 2q
  s.step(id, {1 - 5 * kQ, 1 + 3 * kQ}, m, {});        // split
  EXPECT_EQ(s.counter.counts().ambiguous[0], 1);
  EXPECT_EQ(s.count(0, 1), 0);
  EXPECT_EQ(s.count(0, 2), 0);
}

TEST(AnalysisCrossings, WallAttachedAggregateIsNotCounted) {
  // A pair with one particle in wall contact (or frozen) slides across the plane: not counted;
  // a free singlet crossing in the same steps is.
  Script s({1.0});
  const std::vector<std::int64_t> id = {3, 4, 9};
  const std::vector<double> m = {1, 1, 1};
  const std::vector<std::uint8_t> wall = {0, 1, 0};
  s.step(id, {1 - 4 * kQ, 1 - 2 * kQ, 1 - 1 * kQ}, m, {{0, 1}}, wall);
  s.step(id, {1 + 2 * kQ, 1 + 4 * kQ, 1 + 1 * kQ}, m, {{0, 1}}, wall);
  EXPECT_EQ(s.count(0, 2), 0);
  EXPECT_EQ(s.count(0, 1), 1);
  for (auto v : s.counter.counts().ambiguous) EXPECT_EQ(v, 0);
}

TEST(AnalysisCrossings, SizeClassesAndOpenLastClass) {
  // Chains of 1, 5, 19, 20 and 25 particles all cross plane x = 1 in one step: classes 1, 5,
  // 19, and the last class (≥ 20) twice, carrying 45 particles. Two planes: the second (x = 3)
  // sees nothing.
  Script s({1.0, 3.0});
  std::vector<std::int64_t> id;
  std::vector<double> m, x0, x1;
  std::vector<Edge> e;
  for (int size : {1, 5, 19, 20, 25}) {
    for (int q = 0; q < size; ++q) {
      if (q)
        e.push_back(
            {static_cast<std::int32_t>(id.size() - 1), static_cast<std::int32_t>(id.size())});
      id.push_back(static_cast<std::int64_t>(id.size()));
      m.push_back(1);
      // every chain centred on 1 − q0 then 1 + q0 (symmetric offsets: COM exact)
      const double off = (q - 0.5 * (size - 1)) * kQ;
      x0.push_back(1 - 0.5 * kQ + off);
      x1.push_back(1 + 0.5 * kQ + off);
    }
  }
  s.step(id, x0, m, e);
  s.step(id, x1, m, e);
  const auto& c = s.counter.counts();
  std::vector<std::int64_t> want(40, 0), want_p(40, 0);
  want[0] = 1, want[4] = 1, want[18] = 1, want[19] = 2;
  want_p[0] = 1, want_p[4] = 5, want_p[18] = 19, want_p[19] = 45;
  EXPECT_EQ(c.count, want);
  EXPECT_EQ(c.particles, want_p);
  // a counter with 3 classes puts 5, 19, 20, 25 all in "≥ 3"
  Script t({1.0}, 3);
  t.step(id, x0, m, e);
  t.step(id, x1, m, e);
  EXPECT_EQ(t.counter.counts().count, (std::vector<std::int64_t>{1, 0, 4}));
  EXPECT_EQ(t.counter.counts().particles, (std::vector<std::int64_t>{1, 0, 69}));
}

TEST(AnalysisCrossings, PeriodicUnwrappedDisplacementAndNewMembers) {
  // Periodic x of length 2, plane at x = 2 (≡ 0). A pair straddling the boundary (members at
  // 2 − 2q and 0 + q, i.e. unwrapped 2 − 2q and 2 + q: COM 2 − q/2) moves by 2q: one forward
  // crossing (a wrapped mean, ≈ 1, would see none). A singlet moving from 2 − q to q (wrapped by
  // the DEM) crosses too. Then a new particle (id 7) joins the pair: that step is skipped.
  Script s({2.0}, 20, true, 2.0);
  s.step({0, 1, 5}, {2 - 2 * kQ, 1 * kQ, 2 - 1 * kQ}, {1, 1, 1}, {{0, 1}});
  s.step({0, 1, 5}, {0 * kQ, 3 * kQ, 1 * kQ}, {1, 1, 1}, {{0, 1}});
  EXPECT_EQ(s.count(0, 2), 1);
  EXPECT_EQ(s.count(0, 1), 1);
  EXPECT_DOUBLE_EQ(s.counter.com()[0], 1.5 * kQ);  // wrapped into [0, 2)
  s.step({0, 1, 5, 7}, {1 * kQ, 4 * kQ, 2 * kQ, 5 * kQ}, {1, 1, 1, 1}, {{0, 1}, {1, 3}});
  EXPECT_EQ(s.counter.counts().skipped_new, 1);
  EXPECT_EQ(s.count(0, 3), 0);
}

TEST(AnalysisProfileBins, LinearAndParabolicFieldsExactToRoundOff) {
  // 40 bins over [0, 0.25e-3]. In each bin, m = 6 samples at the centre ± (k + ½)h: the mean of
  // a linear field is its value at the centre; for u = y (H − y) the mean is u(c) − mean(δ²)
  // exactly (δ the offsets), which the test computes independently.
  const double H = 0.25e-3;
  ProfileBins pb{40, 0.0, H};
  BinSums lin, par;
  lin.resize(40, 1);
  par.resize(40, 1);
  const double w = pb.width(), h = w / 8;
  const double d[6] = {-2.5 * h, -1.5 * h, -0.5 * h, 0.5 * h, 1.5 * h, 2.5 * h};
  double md2 = 0;
  for (double v : d) md2 += v * v / 6;
  auto ulin = [](double y) { return 3.0e-3 + 12.0 * y; };
  auto upar = [&](double y) { return y * (H - y); };
  for (int b = 0; b < 40; ++b)
    for (double v : d) {
      const double y = pb.centre(b) + v;
      ASSERT_EQ(pb.bin(y), b);
      lin.add(pb.bin(y), ulin(y));
      par.add(pb.bin(y), upar(y));
    }
  for (int b = 0; b < 40; ++b) {
    const double c = (b + 0.5) * H / 40;
    EXPECT_NEAR(lin.mean(b), ulin(c), 4e-15 * ulin(H)) << "bin " << b;
    EXPECT_NEAR(par.mean(b), upar(c) - md2, 1e-14 * upar(0.5 * H)) << "bin " << b;
    EXPECT_EQ(lin.count[static_cast<std::size_t>(b)], 6);
  }
  // edges: lo and hi belong to the first and last bins, outside is dropped
  EXPECT_EQ(pb.bin(0.0), 0);
  EXPECT_EQ(pb.bin(H), 39);
  EXPECT_EQ(pb.bin(-1e-12), -1);
  EXPECT_EQ(pb.bin(H * (1 + 1e-12)), -1);
  // windows merge: two halves of the samples give the sums of the whole
  BinSums a, b2;
  a.resize(40, 1), b2.resize(40, 1);
  for (int b = 0; b < 40; ++b)
    for (int k = 0; k < 6; ++k) (k < 3 ? a : b2).add(b, ulin(pb.centre(b) + d[k]));
  a.merge(b2);
  for (int b = 0; b < 40; ++b) EXPECT_NEAR(a.mean(b), lin.mean(b), 4e-15 * ulin(H));
  EXPECT_EQ(a.count, lin.count);
}

}  // namespace
