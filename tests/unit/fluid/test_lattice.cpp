// Lattice identities (physics.md §2.1): weights, isotropy to fourth order, opposites.
#include <gtest/gtest.h>

#include "lbdem/lattice/d2q9.hpp"
#include "lbdem/lattice/d3q19.hpp"

namespace lbdem::lattice {
namespace {

template <class L>
void check_identities() {
  const double cs2 = L::cs2;
  double s0 = 0, s1[3] = {0, 0, 0}, s2[3][3] = {}, s3[3][3][3] = {}, s4[3][3][3][3] = {};
  for (int i = 0; i < L::Q; ++i) {
    const double w = L::w[i];
    s0 += w;
    for (int a = 0; a < 3; ++a) {
      s1[a] += w * L::c[i][a];
      for (int b = 0; b < 3; ++b) {
        s2[a][b] += w * L::c[i][a] * L::c[i][b];
        for (int g = 0; g < 3; ++g) {
          s3[a][b][g] += w * L::c[i][a] * L::c[i][b] * L::c[i][g];
          for (int d = 0; d < 3; ++d)
            s4[a][b][g][d] += w * L::c[i][a] * L::c[i][b] * L::c[i][g] * L::c[i][d];
        }
      }
    }
  }
  EXPECT_NEAR(s0, 1.0, 1e-15);
  auto delta = [](int a, int b) { return a == b ? 1.0 : 0.0; };
  for (int a = 0; a < L::D; ++a) {
    EXPECT_NEAR(s1[a], 0.0, 1e-15);
    for (int b = 0; b < L::D; ++b) {
      EXPECT_NEAR(s2[a][b], cs2 * delta(a, b), 1e-15);
      for (int g = 0; g < L::D; ++g) {
        EXPECT_NEAR(s3[a][b][g], 0.0, 1e-15);
        for (int d = 0; d < L::D; ++d)
          EXPECT_NEAR(s4[a][b][g][d],
                      cs2 * cs2 *
                          (delta(a, b) * delta(g, d) + delta(a, g) * delta(b, d) +
                           delta(a, d) * delta(b, g)),
                      1e-15)
              << a << b << g << d;
      }
    }
  }
  for (int i = 0; i < L::Q; ++i) {
    const int o = L::opp[i];
    EXPECT_EQ(L::opp[o], i);
    EXPECT_DOUBLE_EQ(L::w[o], L::w[i]);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(L::c[o][a], -L::c[i][a]);
    if (L::D == 2) {
      EXPECT_EQ(L::c[i][2], 0);
    }
  }
  EXPECT_EQ(L::c[0][0] * L::c[0][0] + L::c[0][1] * L::c[0][1] + L::c[0][2] * L::c[0][2], 0);
}

TEST(Lattice, D2Q9Identities) {
  check_identities<D2Q9>();
}
TEST(Lattice, D3Q19Identities) {
  check_identities<D3Q19>();
}

TEST(Lattice, D2Q9OrderOfPhysicsMd) {
  // physics.md §2.1 table
  const int cx[9] = {0, 1, 0, -1, 0, 1, -1, -1, 1}, cy[9] = {0, 0, 1, 0, -1, 1, 1, -1, -1};
  const int opp[9] = {0, 3, 4, 1, 2, 7, 8, 5, 6};
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(D2Q9::c[i][0], cx[i]);
    EXPECT_EQ(D2Q9::c[i][1], cy[i]);
    EXPECT_EQ(D2Q9::opp[i], opp[i]);
  }
}

TEST(Lattice, D3Q19HasNoCorners) {
  for (int i = 0; i < D3Q19::Q; ++i) {
    const int n = std::abs(D3Q19::c[i][0]) + std::abs(D3Q19::c[i][1]) + std::abs(D3Q19::c[i][2]);
    EXPECT_LE(n, 2);
    EXPECT_DOUBLE_EQ(D3Q19::w[i], n == 0 ? 1.0 / 3 : n == 1 ? 1.0 / 18 : 1.0 / 36);
  }
}

}  // namespace
}  // namespace lbdem::lattice
