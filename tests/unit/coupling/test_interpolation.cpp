// Coupling kernels, stencils and the diffusion filter against exact identities
// (physics.md §5.2, §5.5, §5.6).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "lbdem/coupling/kernels/filter.hpp"
#include "lbdem/coupling/kernels/interpolation.hpp"

using namespace lbdem::coupling;

namespace {

const double kPi = std::acos(-1.0);
const Kernel kKernels[] = {Kernel::kHat, Kernel::kPeskin4};

/// Deterministic uniform numbers in [0, 1) (splitmix64), identical on every platform.
struct Rng {
  std::uint64_t s;
  double uniform() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
};

std::int64_t n_nodes(const Grid& g) {
  return std::int64_t{g.n[0]} * g.n[1] * g.n[2];
}

/// Integer coordinates of a node index.
std::array<std::int64_t, 3> coords(const Grid& g, std::int64_t node) {
  return {node % g.n[0], (node / g.n[0]) % g.n[1], node / (std::int64_t{g.n[0]} * g.n[1])};
}

double sum_w(const Stencil& s) {
  double t = 0;
  for (int e = 0; e < s.count; ++e) t += s.w[e];
  return t;
}

/// Pipe along x: fluid where (j+½−R)² + (k+½−R)² < R², plus optional random interior solids.
std::vector<std::uint8_t> pipe_mask(const Grid& g, double R, double solid_fraction, Rng* rng) {
  std::vector<std::uint8_t> m(n_nodes(g));
  for (std::int64_t node = 0; node < n_nodes(g); ++node) {
    const auto c = coords(g, node);
    const double y = c[1] + 0.5 - R, z = c[2] + 0.5 - R;
    m[node] = y * y + z * z < R * R;
    if (rng != nullptr && rng->uniform() < solid_fraction) m[node] = 0;
  }
  return m;
}

Grid pipe_grid(const std::uint8_t* fluid) {
  Grid g;
  g.n = {12, 16, 16};  // R = 8, nx = 12 periodic
  g.periodic = {true, false, false};
  g.fluid = fluid;
  return g;
}

void expect_fluid_nodes_only(const Grid& g, const Stencil& s) {
  for (int e = 0; e < s.count; ++e) {
    ASSERT_GE(s.node[e], 0);
    ASSERT_LT(s.node[e], n_nodes(g));
    EXPECT_TRUE(g.fluid == nullptr || g.fluid[s.node[e]] != 0) << "solid node " << s.node[e];
    EXPECT_GT(s.w[e], 0.0);
  }
}

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double t = 0;
  for (std::size_t e = 0; e < a.size(); ++e) t += a[e] * b[e];
  return t;
}

double abs_dot(const std::vector<double>& a, const std::vector<double>& b) {
  double t = 0;
  for (std::size_t e = 0; e < a.size(); ++e) t += std::fabs(a[e] * b[e]);
  return t;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Kernels

TEST(CouplingKernel, Formulas) {
  EXPECT_EQ(kernel_support(Kernel::kHat), 2);
  EXPECT_EQ(kernel_support(Kernel::kPeskin4), 4);
  EXPECT_EQ(kernel_1d(Kernel::kHat, 0.0), 1.0);
  EXPECT_EQ(kernel_1d(Kernel::kHat, 0.25), 0.75);
  EXPECT_EQ(kernel_1d(Kernel::kHat, -0.25), 0.75);
  EXPECT_EQ(kernel_1d(Kernel::kHat, 1.0), 0.0);
  EXPECT_EQ(kernel_1d(Kernel::kHat, -1.5), 0.0);
  // Peskin-4 at the nodes and half-nodes (physics.md §5.5 formulas, both branches).
  const Kernel p = Kernel::kPeskin4;
  EXPECT_EQ(kernel_1d(p, 0.0), 0.5);
  EXPECT_EQ(kernel_1d(p, 1.0), 0.25);
  EXPECT_EQ(kernel_1d(p, -1.0), 0.25);
  EXPECT_EQ(kernel_1d(p, 2.0), 0.0);
  EXPECT_EQ(kernel_1d(p, -2.5), 0.0);
  EXPECT_DOUBLE_EQ(kernel_1d(p, 0.5), (2 + std::sqrt(2.0)) / 8);
  EXPECT_DOUBLE_EQ(kernel_1d(p, -1.5), (2 - std::sqrt(2.0)) / 8);
  // Continuity of the two branches at |r| = 1 and at the support edge |r| = 2.
  EXPECT_NEAR(kernel_1d(p, 1 - 1e-12), kernel_1d(p, 1 + 1e-12), 1e-11);
  EXPECT_NEAR(kernel_1d(p, 2 - 1e-12), 0.0, 1e-11);
}

TEST(CouplingKernel, Peskin4Identities) {
  // Σ_even φ = Σ_odd φ = ½, Σφ² = 3/8, for any shift. Each sum has ≤ 4 terms of O(1), each
  // within a few ulps, so 1e-15 (≈ 9 ulps of ½) is a round-off bound.
  for (int m = 0; m <= 1000; ++m) {
    const double s = m / 1000.0;
    double even = 0, odd = 0, sq = 0, first = 0;
    for (int j = -3; j <= 3; ++j) {
      const double f = kernel_1d(Kernel::kPeskin4, j - s);
      ((j % 2 == 0) ? even : odd) += f;
      sq += f * f;
      first += (j - s) * f;
    }
    EXPECT_NEAR(even, 0.5, 1e-15) << s;
    EXPECT_NEAR(odd, 0.5, 1e-15) << s;
    EXPECT_NEAR(sq, 0.375, 1e-15) << s;
    EXPECT_NEAR(first, 0.0, 1e-15) << s;
  }
}

// ---------------------------------------------------------------------------------------------
// Stencils

TEST(CouplingStencil, MomentsAwayFromWalls) {
  // Σw = 1 and Σ(ξ_j − ξ_p)w = 0 are exact for the kernels; round-off on ≤ 64 O(1) products is
  // ~1e-16 each, so 1e-14 is a safe bound. The weights must be the plain tensor products
  // (no renormalisation changes them away from walls).
  Rng rng{11};
  for (int dim = 2; dim <= 3; ++dim) {
    Grid g;
    g.dim = dim;
    g.n = {16, 16, dim == 3 ? 16 : 1};
    for (Kernel k : kKernels) {
      const int sup = kernel_support(k);
      for (int t = 0; t < 2000; ++t) {
        const double xi[3] = {rng.uniform(4, 12), rng.uniform(4, 12), rng.uniform(4, 12)};
        Stencil s;
        make_stencil(g, k, xi, s);
        ASSERT_GT(s.count, 0);
        ASSERT_LE(s.count, dim == 3 ? sup * sup * sup : sup * sup);
        double m[3] = {0, 0, 0};
        for (int e = 0; e < s.count; ++e) {
          const auto c = coords(g, s.node[e]);
          double prod = 1;
          for (int a = 0; a < dim; ++a) {
            m[a] += (c[a] + 0.5 - xi[a]) * s.w[e];
            prod *= kernel_1d(k, c[a] + 0.5 - xi[a]);
          }
          EXPECT_NEAR(s.w[e], prod, 1e-15);
          if (dim == 2) {
            EXPECT_EQ(c[2], 0);
          }
        }
        EXPECT_NEAR(sum_w(s), 1.0, 1e-14);
        for (int a = 0; a < dim; ++a) EXPECT_NEAR(m[a], 0.0, 1e-14) << "axis " << a;
      }
    }
  }
}

TEST(CouplingStencil, PeriodicWrap) {
  Grid g;
  g.n = {16, 8, 8};
  g.periodic = {true, false, false};
  for (Kernel k : kKernels) {
    const double xi[3] = {0.3, 4.2, 3.7};
    Stencil s;
    make_stencil(g, k, xi, s);
    // x-marginal: node i gets φ(i + ½ − ξ) with i unwrapped (−2, −1 → 14, 15).
    double marg[16] = {0};
    for (int e = 0; e < s.count; ++e) marg[coords(g, s.node[e])[0]] += s.w[e];
    const int sup = kernel_support(k);
    for (int o = 0; o < sup; ++o) {
      const int i = (k == Kernel::kHat ? -1 : -2) + o;
      EXPECT_NEAR(marg[(i + 16) % 16], kernel_1d(k, i + 0.5 - xi[0]), 1e-15) << i;
    }
    EXPECT_GT(marg[15], 0.1);  // weight reaches the far end
    EXPECT_NEAR(sum_w(s), 1.0, 1e-14);
    // One period further gives the same nodes in the same order; weights agree to the
    // round-off of ξ − ½ at |ξ| ≈ 16 (≈ 4e-15).
    const double xi2[3] = {16.3, 4.2, 3.7};
    Stencil s2;
    make_stencil(g, k, xi2, s2);
    ASSERT_EQ(s2.count, s.count);
    for (int e = 0; e < s.count; ++e) {
      EXPECT_EQ(s2.node[e], s.node[e]);
      EXPECT_NEAR(s2.w[e], s.w[e], 1e-14);
    }
  }
  // A periodic axis shorter than the support folds onto itself: nodes are merged, Σw = 1.
  Grid t;
  t.n = {2, 3, 1};
  t.periodic = {true, true, true};
  const double xi[3] = {0.9, 1.3, 0.5};
  Stencil s;
  make_stencil(t, Kernel::kPeskin4, xi, s);
  EXPECT_EQ(s.count, 6);
  EXPECT_NEAR(sum_w(s), 1.0, 1e-14);
}

TEST(CouplingStencil, FlatWall) {
  // Non-periodic y: the wall is the box face ξ_y = 0 (and ξ_y = 12), or a solid layer j = 0 with
  // the wall at ξ_y = 1. Dropped nodes are renormalised away; because the mask factorises the
  // y-marginal is φ(j+½−ξ)/Σ_kept φ and the x,z marginals stay φ, exact to round-off.
  for (int solid_layer = 0; solid_layer <= 1; ++solid_layer) {
    Grid g;
    g.n = {8, 12, 8};
    g.periodic = {true, false, true};
    std::vector<std::uint8_t> mask(n_nodes(g), 1);
    for (std::int64_t node = 0; node < n_nodes(g); ++node)
      if (solid_layer && coords(g, node)[1] == 0) mask[node] = 0;
    g.fluid = mask.data();
    const double wall = solid_layer;
    for (Kernel k : kKernels) {
      for (double d : {0.5, 0.25, -0.5, -0.25}) {  // centre at distance |d| from either wall
        const double yw = d > 0 ? wall + d : 12 + d;
        const double xi[3] = {3.3, yw, 5.6};
        Stencil s;
        make_stencil(g, k, xi, s);
        EXPECT_NEAR(sum_w(s), 1.0, 1e-14);
        expect_fluid_nodes_only(g, s);
        double my[12] = {0}, mx[8] = {0};
        for (int e = 0; e < s.count; ++e) {
          const auto c = coords(g, s.node[e]);
          my[c[1]] += s.w[e];
          mx[c[0]] += s.w[e];
        }
        double kept = 0;
        for (int j = solid_layer; j < 12; ++j) kept += kernel_1d(k, j + 0.5 - yw);
        for (int j = 0; j < 12; ++j) {
          const double want = j < solid_layer ? 0.0 : kernel_1d(k, j + 0.5 - yw) / kept;
          EXPECT_NEAR(my[j], want, 1e-15) << "j " << j << " d " << d;
        }
        for (int i = 0; i < 8; ++i) EXPECT_NEAR(mx[i], kernel_1d(k, i + 0.5 - 3.3), 1e-15);
      }
    }
  }
}

TEST(CouplingStencil, PipeCurvedWall) {
  std::vector<std::uint8_t> mask = pipe_mask(pipe_grid(nullptr), 8.0, 0, nullptr);
  const Grid g = pipe_grid(mask.data());
  const double R = 8;
  int total = 0;
  for (Kernel k : kKernels) {
    for (double rho : {R - 0.25, R - 0.5, R - 1.0, R - 1.5}) {
      for (int m = 0; m < 48; ++m) {
        const double th = 2 * kPi * m / 48 + 0.1;
        const double xi[3] = {0.37 * m, R + rho * std::cos(th), R + rho * std::sin(th)};
        Stencil s;
        make_stencil(g, k, xi, s);
        ASSERT_GT(s.count, 0) << rho << " " << th;
        EXPECT_NEAR(sum_w(s), 1.0, 1e-14);
        expect_fluid_nodes_only(g, s);
        ++total;
      }
    }
  }
  EXPECT_EQ(total, 2 * 4 * 48);
}

TEST(CouplingStencil, SolidNodesNeverInStencil) {
  Grid g;
  g.n = {10, 10, 10};
  g.periodic = {true, false, false};
  Rng rng{7};
  std::vector<std::uint8_t> mask(n_nodes(g));
  for (auto& v : mask) v = rng.uniform() > 0.4;
  g.fluid = mask.data();
  // Brute-force nearest fluid node (minimal image on x) for checking the fallback.
  auto nearest_d2 = [&](const double xi[3]) {
    double best = 1e300;
    for (std::int64_t node = 0; node < n_nodes(g); ++node) {
      if (!mask[node]) continue;
      const auto c = coords(g, node);
      double dx = std::fabs(c[0] + 0.5 - xi[0]);
      dx = std::fmod(dx, 10.0);
      dx = std::fmin(dx, 10.0 - dx);
      const double dy = c[1] + 0.5 - xi[1], dz = c[2] + 0.5 - xi[2];
      best = std::fmin(best, dx * dx + dy * dy + dz * dz);
    }
    return best;
  };
  int fallbacks = 0, empty = 0;
  for (Kernel k : kKernels) {
    for (int t = 0; t < 4000; ++t) {
      const double xi[3] = {rng.uniform(-3, 13), rng.uniform(-3, 13), rng.uniform(-3, 13)};
      Stencil s;
      make_stencil(g, k, xi, s);
      expect_fluid_nodes_only(g, s);
      if (s.count == 0) {
        ++empty;
        EXPECT_GT(nearest_d2(xi), 4.0);
        continue;
      }
      EXPECT_NEAR(sum_w(s), 1.0, 1e-14);
      // A lone node outside the kernel's support (|Δξ| ≥ support/2 on some axis) can only come
      // from the fallback: it must be a nearest fluid node, within 2 cells.
      const auto c = coords(g, s.node[0]);
      double d2 = 0, dmax = 0;
      for (int a = 0; a < 3; ++a) {
        double d = c[a] + 0.5 - xi[a];
        if (a == 0) d -= 10.0 * std::round(d / 10.0);
        d2 += d * d;
        dmax = std::fmax(dmax, std::fabs(d));
      }
      if (s.count == 1 && dmax >= 0.5 * kernel_support(k)) {
        ++fallbacks;
        EXPECT_EQ(s.w[0], 1.0);
        EXPECT_NEAR(d2, nearest_d2(xi), 1e-12);
        EXPECT_LE(d2, 4.0);
      }
    }
  }
  EXPECT_GT(empty, 0);      // far outside the non-periodic ends
  EXPECT_GT(fallbacks, 0);  // just outside them, or surrounded by solids
  // Explicit fallback: all solid but node (5,3) in 2D; distance 2 exactly is within, 2.1 not.
  Grid h;
  h.dim = 2;
  h.n = {8, 8, 1};
  std::vector<std::uint8_t> one(64, 0);
  one[5 + 8 * 3] = 1;
  h.fluid = one.data();
  for (Kernel k : kKernels) {
    // Distance 2 exactly: Peskin-4 gives φ(2) = 0, the hat 0, so both use the fallback.
    const double at2[3] = {3.5, 3.5, 0}, at21[3] = {3.4, 3.5, 0}, inside[3] = {5.2, 3.9, 0};
    Stencil s;
    make_stencil(h, k, at2, s);
    ASSERT_EQ(s.count, 1);
    EXPECT_EQ(s.node[0], 5 + 8 * 3);
    EXPECT_EQ(s.w[0], 1.0);
    make_stencil(h, k, at21, s);
    EXPECT_EQ(s.count, 0);
    make_stencil(h, k, inside, s);  // the kernel itself keeps only this node: renormalised to 1
    ASSERT_EQ(s.count, 1);
    EXPECT_EQ(s.node[0], 5 + 8 * 3);
    EXPECT_EQ(s.w[0], 1.0);
  }
  // Non-finite position: nothing.
  Stencil s;
  const double bad[3] = {NAN, 1, 1};
  make_stencil(g, Kernel::kHat, bad, s);
  EXPECT_EQ(s.count, 0);
}

TEST(CouplingStencil, InterpSpreadAdjoint) {
  // Σ_p F_p·interp(f)(x_p) = Σ_j f_j·spread(F)_j is one double sum in two orders, so its relative
  // error is round-off (~1e-15); 1e-12 as asked. Also with the filter: spread then D, and D^T
  // then interpolate, and Σ_j spread(F)_j = Σ_p F_p (momentum, §5.6).
  Rng rng{3};
  std::vector<std::uint8_t> mask = pipe_mask(pipe_grid(nullptr), 8.0, 0.05, &rng);
  const Grid g = pipe_grid(mask.data());
  const int comps = 3, np = 500;
  std::vector<double> f(comps * n_nodes(g));
  for (auto& v : f) v = rng.uniform(-1, 1);
  std::vector<Stencil> st(np);
  std::vector<double> F(comps * np);
  for (int p = 0; p < np; ++p) {
    const double r = 7.9 * std::sqrt(rng.uniform()), th = 2 * kPi * rng.uniform();
    const double xi[3] = {rng.uniform(0, 12), 8 + r * std::cos(th), 8 + r * std::sin(th)};
    make_stencil(g, Kernel::kPeskin4, xi, st[p]);
    ASSERT_GT(st[p].count, 0);
    for (int c = 0; c < comps; ++c) F[comps * p + c] = rng.uniform(-1, 1);
  }
  auto interp = [&](const std::vector<double>& field) {
    std::vector<double> u(comps * np, 0.0);
    for (int p = 0; p < np; ++p)
      for (int e = 0; e < st[p].count; ++e)
        for (int c = 0; c < comps; ++c)
          u[comps * p + c] += st[p].w[e] * field[comps * st[p].node[e] + c];
    return u;
  };
  auto spread = [&]() {
    std::vector<double> out(comps * n_nodes(g), 0.0);
    for (int p = 0; p < np; ++p)
      for (int e = 0; e < st[p].count; ++e)
        for (int c = 0; c < comps; ++c)
          out[comps * st[p].node[e] + c] += st[p].w[e] * F[comps * p + c];
    return out;
  };
  std::vector<double> scratch;
  for (int passes : {0, 3, 8}) {
    std::vector<double> s = spread();
    diffuse(g, passes, s.data(), comps, scratch);
    std::vector<double> fa = f;
    diffuse(g, passes, fa.data(), comps, scratch, /*adjoint=*/true);
    const std::vector<double> u = interp(fa);
    const double lhs = dot(F, u), rhs = dot(f, s);
    EXPECT_NEAR(lhs, rhs, 1e-12 * abs_dot(f, s)) << passes;
    for (int c = 0; c < comps; ++c) {
      double tf = 0, ts = 0, scale = 0;
      for (int p = 0; p < np; ++p) tf += F[comps * p + c], scale += std::fabs(F[comps * p + c]);
      for (std::int64_t j = 0; j < n_nodes(g); ++j) ts += s[comps * j + c];
      EXPECT_NEAR(ts, tf, 1e-13 * scale) << passes;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Filter

TEST(CouplingFilter, Conservation) {
  // Each link moves ¼(a − b) out of one node into the other, so Σ is exact up to round-off of
  // O(1) values over 8·3 sweeps: well inside 1e-13 relative.
  Rng rng{5};
  for (int dim = 2; dim <= 3; ++dim) {
    std::vector<std::uint8_t> mask = pipe_mask(pipe_grid(nullptr), 8.0, 0.1, &rng);
    Grid g = pipe_grid(mask.data());
    if (dim == 2) {  // 2D: channel y-walls, periodic x, 10% solid nodes
      g.dim = 2;
      g.n = {12, 16, 1};
      for (std::int64_t e = 0; e < n_nodes(g); ++e) mask[e] = rng.uniform() > 0.1;
    }
    const int comps = 3;
    std::vector<double> f(comps * n_nodes(g)), scratch;
    for (auto& v : f) v = rng.uniform(0.5, 1.5);
    double before[comps] = {0, 0, 0};
    for (std::int64_t e = 0; e < n_nodes(g); ++e)
      for (int c = 0; c < comps; ++c) before[c] += f[comps * e + c];
    diffuse(g, 8, f.data(), comps, scratch);
    for (int c = 0; c < comps; ++c) {
      double after = 0;
      for (std::int64_t e = 0; e < n_nodes(g); ++e) after += f[comps * e + c];
      EXPECT_NEAR(after, before[c], 1e-13 * before[c]) << "dim " << dim << " comp " << c;
    }
  }
}

TEST(CouplingFilter, DeltaVariance) {
  // A delta in a periodic box wide enough not to wrap (support ±passes): the 1-2-1 stencil
  // has variance ½ per pass per axis. Values are dyadic, so the result is exact up to the
  // round-off of the moment sums: 1e-12.
  for (int dim = 2; dim <= 3; ++dim) {
    for (int passes : {1, 5, 8}) {
      Grid g;
      g.dim = dim;
      g.n = {24, 24, dim == 3 ? 24 : 1};
      g.periodic = {true, true, true};
      std::vector<double> f(n_nodes(g), 0.0), scratch;
      const std::int64_t centre = 12 + 24 * (12 + 24 * (dim == 3 ? 12 : 0));
      f[centre] = 1.0;
      diffuse(g, passes, f.data(), 1, scratch);
      double mass = 0, m1[3] = {0, 0, 0}, m2[3] = {0, 0, 0};
      for (std::int64_t e = 0; e < n_nodes(g); ++e) {
        const auto c = coords(g, e);
        mass += f[e];
        for (int a = 0; a < dim; ++a) {
          const double d = static_cast<double>(c[a]) - 12.0;
          m1[a] += d * f[e];
          m2[a] += d * d * f[e];
        }
      }
      EXPECT_NEAR(mass, 1.0, 1e-14);
      for (int a = 0; a < dim; ++a) {
        EXPECT_NEAR(m1[a], 0.0, 1e-12);
        EXPECT_NEAR(m2[a], 0.5 * passes, 1e-12) << "dim " << dim << " passes " << passes;
      }
    }
  }
}

TEST(CouplingFilter, ConstantStaysConstant) {
  // in + ¼(c − c) = in exactly in floating point: bitwise unchanged. Solid values untouched.
  Rng rng{9};
  std::vector<std::uint8_t> mask = pipe_mask(pipe_grid(nullptr), 8.0, 0.1, &rng);
  const Grid g = pipe_grid(mask.data());
  std::vector<double> f(2 * n_nodes(g)), scratch;
  for (std::int64_t e = 0; e < n_nodes(g); ++e) {
    f[2 * e] = mask[e] ? 3.7 : -1.0;
    f[2 * e + 1] = mask[e] ? -0.25 : 42.0;
  }
  const std::vector<double> f0 = f;
  diffuse(g, 8, f.data(), 2, scratch);
  for (std::size_t e = 0; e < f.size(); ++e) ASSERT_EQ(f[e], f0[e]) << e;
}

TEST(CouplingFilter, Symmetry) {
  // ⟨a, D b⟩ = ⟨D^T a, b⟩ with D^T = D for even passes; round-off only, so 1e-13 relative.
  Rng rng{13};
  std::vector<std::uint8_t> mask = pipe_mask(pipe_grid(nullptr), 8.0, 0.1, &rng);
  Grid pipe = pipe_grid(mask.data());
  Grid box;  // flat box walls, no interior solids: the sweeps commute, any passes symmetric
  box.n = {9, 10, 11};
  box.periodic = {true, false, false};
  std::vector<double> scratch;
  auto asym = [&](const Grid& g, int passes, bool adjoint) {
    std::vector<double> a(2 * n_nodes(g)), b(2 * n_nodes(g));
    for (auto& v : a) v = rng.uniform(-1, 1);
    for (auto& v : b) v = rng.uniform(-1, 1);
    std::vector<double> Da = a, Db = b;
    diffuse(g, passes, Da.data(), 2, scratch, adjoint);
    diffuse(g, passes, Db.data(), 2, scratch);
    return std::fabs(dot(a, Db) - dot(Da, b)) / abs_dot(a, Db);
  };
  for (int passes : {2, 8}) {
    EXPECT_LT(asym(pipe, passes, false), 1e-13) << passes;
    EXPECT_LT(asym(pipe, passes, true), 1e-13) << passes;
  }
  for (int passes : {1, 3}) {
    EXPECT_LT(asym(box, passes, false), 1e-13) << passes;
    EXPECT_LT(asym(pipe, passes, true), 1e-13) << passes;
    // Beside solid nodes the y and z sweeps do not commute: for odd passes D itself is not
    // symmetric, which is why `adjoint` exists (this documents it; the gap is O(1e-3)).
    EXPECT_GT(asym(pipe, passes, false), 1e-8) << passes;
  }
}

TEST(CouplingFilter, RowRunsMatchNodeByNode) {
  // The sweeps take a row whose nodes all have the same link masks as one flat run: the same
  // expression per value, so the result must be bitwise the node-by-node formula of diffuse()'s
  // comment, written out here from the coordinates. Grids with every kind of row: a pipe (open,
  // closed and wall rows), the same with scattered solid nodes (rows of mixed masks), a closed-x
  // pipe (end nodes without a wrap), a box periodic across y, and a 2D channel.
  Rng rng{23};
  auto reference = [](const Grid& g, int passes, std::vector<double> f, int comps) {
    const int naxes = g.dim == 2 ? 2 : 3;
    std::vector<double> out(f.size());
    const auto fluid = [&](std::int64_t node) { return g.fluid == nullptr || g.fluid[node]; };
    for (int p = 0; p < passes; ++p)
      for (int s = 0; s < naxes; ++s) {
        const int axis = p % 2 == 0 ? s : naxes - 1 - s;
        if (g.n[axis] < 2) continue;
        const std::int64_t stride = axis == 0 ? 1 : axis == 1 ? g.n[0] : g.n[0] * g.n[1];
        for (std::int64_t node = 0; node < n_nodes(g); ++node) {
          const std::int64_t pos = coords(g, node)[axis], na = g.n[axis];
          // neighbour inside the box (wrapped), or the node itself beyond a closed end
          const std::int64_t up = pos + 1 < na       ? node + stride
                                  : g.periodic[axis] ? node - (na - 1) * stride
                                                     : node;
          const std::int64_t dn = pos > 0            ? node - stride
                                  : g.periodic[axis] ? node + (na - 1) * stride
                                                     : node;
          const bool ou = fluid(node) && up != node && fluid(up);
          const bool od = fluid(node) && dn != node && fluid(dn);
          const double a = 0.25 * (ou ? 1.0 : 0.0), b = 0.25 * (od ? 1.0 : 0.0);
          for (int q = 0; q < comps; ++q) {
            const double c = f[comps * node + q];
            out[comps * node + q] = c + a * (f[comps * up + q] - c) + b * (f[comps * dn + q] - c);
          }
        }
        f.swap(out);
      }
    return f;
  };
  std::vector<std::uint8_t> pipe = pipe_mask(pipe_grid(nullptr), 8.0, 0.0, nullptr);
  std::vector<std::uint8_t> porous = pipe_mask(pipe_grid(nullptr), 8.0, 0.05, &rng);
  Grid closed_x = pipe_grid(pipe.data());
  closed_x.periodic = {false, false, false};
  Grid box;
  box.n = {9, 10, 11};
  box.periodic = {false, true, false};
  Grid channel;
  channel.dim = 2;
  channel.n = {12, 16, 1};
  channel.periodic = {true, false, false};
  const Grid grids[] = {pipe_grid(pipe.data()), pipe_grid(porous.data()), closed_x, box, channel};
  for (const Grid& g : grids)
    for (int comps : {1, 3, 5, 7}) {
      std::vector<double> f(comps * n_nodes(g)), scratch;
      for (auto& v : f) v = rng.uniform(-1, 1);
      const std::vector<double> want = reference(g, 4, f, comps);
      diffuse(g, 4, f.data(), comps, scratch);
      ASSERT_EQ(std::memcmp(f.data(), want.data(), f.size() * sizeof(double)), 0)
          << "grid " << g.n[0] << "x" << g.n[1] << "x" << g.n[2] << " comps " << comps;
    }
}

TEST(CouplingFilter, ThreadCountIndependent) {
  Rng rng{17};
  Grid g;
  g.n = {40, 36, 30};
  g.periodic = {true, false, true};
  std::vector<std::uint8_t> mask(n_nodes(g));
  for (auto& v : mask) v = rng.uniform() > 0.15;
  g.fluid = mask.data();
  std::vector<double> f0(3 * n_nodes(g));
  for (auto& v : f0) v = rng.uniform(-1, 1);
  const int saved = omp_get_max_threads();
  std::vector<std::vector<double>> out;
  for (int threads : {1, 2, 4}) {
    omp_set_num_threads(threads);
    std::vector<double> f = f0, scratch;
    diffuse(g, 5, f.data(), 3, scratch);
    out.push_back(f);
  }
  omp_set_num_threads(saved);
  for (std::size_t r = 1; r < out.size(); ++r)
    EXPECT_EQ(std::memcmp(out[0].data(), out[r].data(), out[0].size() * sizeof(double)), 0);
}

TEST(CouplingFilter, Sigma) {
  for (int passes : {0, 1, 4, 16}) {
    EXPECT_NEAR(filter_sigma(Kernel::kHat, passes), std::sqrt(1.0 / 6 + 0.5 * passes), 1e-15);
    EXPECT_NEAR(filter_sigma(Kernel::kPeskin4, passes),
                std::sqrt(11.0 / 12 - kPi / 8 + 0.5 * passes), 1e-15);
  }
  // Peskin-4 variance averaged over sub-cell positions by the midpoint rule: the kernel is C¹
  // and the error falls as N⁻⁴ (5e-14 at N = 1024), so N = 4096 is good to 1e-13.
  const int N = 4096;
  double avg = 0;
  for (int m = 0; m < N; ++m) {
    const double s = (m + 0.5) / N;
    for (int j = -2; j <= 3; ++j) avg += (j - s) * (j - s) * kernel_1d(Kernel::kPeskin4, j - s);
  }
  avg /= N;
  const double sp = filter_sigma(Kernel::kPeskin4, 0);
  EXPECT_NEAR(avg, sp * sp, 1e-13);
  // End to end: deposit with make_stencil in a periodic box and filter; the variance about ξ_p
  // is the stencil's own second moment plus passes/2 (variances add under convolution), exact
  // to the round-off of the sums.
  Rng rng{19};
  Grid g;
  g.n = {32, 32, 32};
  g.periodic = {true, true, true};
  std::vector<double> f(n_nodes(g)), scratch;
  for (Kernel k : kKernels) {
    for (int t = 0; t < 3; ++t) {
      const double xi[3] = {rng.uniform(14, 18), rng.uniform(14, 18), rng.uniform(14, 18)};
      Stencil s;
      make_stencil(g, k, xi, s);
      std::fill(f.begin(), f.end(), 0.0);
      double v0[3] = {0, 0, 0};
      for (int e = 0; e < s.count; ++e) {
        f[s.node[e]] += s.w[e];
        const auto c = coords(g, s.node[e]);
        for (int a = 0; a < 3; ++a) v0[a] += (c[a] + 0.5 - xi[a]) * (c[a] + 0.5 - xi[a]) * s.w[e];
      }
      diffuse(g, 6, f.data(), 1, scratch);
      for (int a = 0; a < 3; ++a) {
        double v = 0;
        for (std::int64_t e = 0; e < n_nodes(g); ++e) {
          const double d = coords(g, e)[a] + 0.5 - xi[a];
          v += d * d * f[e];
        }
        EXPECT_NEAR(v, v0[a] + 3.0, 1e-12);
      }
    }
  }
}
