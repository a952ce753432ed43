// The half neighbour list against brute force (periodic and walled boxes).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "lbdem/dem/counter_rng.hpp"
#include "lbdem/dem/neighbors/neighbor_list.hpp"

using namespace lbdem;
using namespace lbdem::dem;

namespace {
void check(int dim, std::array<bool, 3> periodic) {
  ParticleStore p;
  const std::array<Real, 3> lo{0, 0, 0}, hi{1e-4, 0.8e-4, dim == 3 ? 0.6e-4 : 0.0};
  for (int i = 0; i < 800; ++i) {
    const Real r = 2e-6 * (1 + 0.5 * counter_uniform(7, 1, i));
    p.add(i, hi[0] * counter_uniform(7, 2, i), hi[1] * counter_uniform(7, 3, i),
          dim == 3 ? hi[2] * counter_uniform(7, 4, i) : 0.0, 0, 0, 0, r, 1000);
  }
  const Real extra = 1e-6, cut = 2 * 3e-6 + extra;
  NeighborList nl;
  nl.configure(dim, lo, hi, periodic, cut);
  std::vector<std::int32_t> perm;
  nl.sort_order(p, perm);
  p.permute(perm);
  nl.build(p, extra);
  std::set<std::pair<std::int64_t, std::int64_t>> listed;
  for (std::size_t k = 0; k < nl.pi.size(); ++k) {
    const auto a = p.id[nl.pi[k]], b = p.id[nl.pj[k]];
    EXPECT_TRUE(listed.insert({std::min(a, b), std::max(a, b)}).second) << "duplicate pair";
  }
  std::size_t expect = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      Real d[3] = {p.x[j] - p.x[i], p.y[j] - p.y[i], p.z[j] - p.z[i]};
      for (int a = 0; a < dim; ++a)
        if (periodic[a]) d[a] -= (hi[a] - lo[a]) * std::round(d[a] / (hi[a] - lo[a]));
      const Real rc = p.r[i] + p.r[j] + extra;
      if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < rc * rc) {
        ++expect;
        EXPECT_TRUE(listed.count({std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])}));
      }
    }
  EXPECT_EQ(listed.size(), expect);
  // Gather CSR: every pair appears once as "in" of its second particle.
  EXPECT_EQ(nl.in_pair.size(), nl.pi.size());
}
}  // namespace

TEST(NeighborList, Periodic3D) {
  check(3, {true, true, true});
}
TEST(NeighborList, Walled3D) {
  check(3, {false, false, false});
}
TEST(NeighborList, Mixed2D) {
  check(2, {true, false, false});
}
