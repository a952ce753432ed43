// Equilibrium moments, Guo source moments, collision invariants and the Guo–Zhao implicit
// velocity (physics.md §2.2–2.4, §3.2).
#include <gtest/gtest.h>

#include <cmath>

#include "lbdem/fluid/collision.hpp"
#include "lbdem/lattice/d2q9.hpp"
#include "lbdem/lattice/d3q19.hpp"

namespace lbdem::fluid {
namespace {

template <class L>
struct Moments {
  double m0 = 0, m1[3] = {0, 0, 0}, m2[3][3] = {};
};
template <class L>
Moments<L> moments_of(const double* f) {
  Moments<L> m;
  for (int i = 0; i < L::Q; ++i) {
    m.m0 += f[i];
    for (int a = 0; a < 3; ++a) {
      m.m1[a] += f[i] * L::c[i][a];
      for (int b = 0; b < 3; ++b) m.m2[a][b] += f[i] * L::c[i][a] * L::c[i][b];
    }
  }
  return m;
}

template <class L>
void equilibrium_moments() {
  const double rho = 1.013, u[3] = {0.031, -0.017, L::D == 3 ? 0.008 : 0.0};
  for (double eps : {1.0, 0.6}) {
    double feq[L::Q];
    equilibrium<L>(rho, u, 1.0 / eps, feq);
    const auto m = moments_of<L>(feq);
    EXPECT_NEAR(m.m0, rho, 1e-15);
    for (int a = 0; a < L::D; ++a) {
      EXPECT_NEAR(m.m1[a], rho * u[a], 1e-15);
      for (int b = 0; b < L::D; ++b)  // Π = ρ uu/ε + ρ c_s² I
        EXPECT_NEAR(m.m2[a][b], rho * u[a] * u[b] / eps + (a == b ? rho / 3.0 : 0.0), 1e-15);
    }
  }
}

template <class L>
void guo_source_moments() {
  const double rho = 0.991, u[3] = {0.02, 0.011, L::D == 3 ? -0.007 : 0.0};
  const double a[3] = {1.3e-4, -2.1e-4, L::D == 3 ? 0.7e-4 : 0.0};
  for (double eps : {1.0, 0.45}) {
    double s[L::Q];
    guo_source<L>(rho, u, a, 1.0 / eps, s);
    const auto m = moments_of<L>(s);
    EXPECT_NEAR(m.m0, 0.0, 1e-18);
    for (int x = 0; x < L::D; ++x) {
      EXPECT_NEAR(m.m1[x], rho * a[x], 1e-18);  // Σ c S = F
      for (int y = 0; y < L::D; ++y)            // Σ cc S = (uF + Fu)/ε
        EXPECT_NEAR(m.m2[x][y], rho * (u[x] * a[y] + a[x] * u[y]) / eps, 1e-18);
    }
  }
}

TEST(FluidKernels, EquilibriumMomentsD2Q9) {
  equilibrium_moments<lattice::D2Q9>();
}
TEST(FluidKernels, EquilibriumMomentsD3Q19) {
  equilibrium_moments<lattice::D3Q19>();
}
TEST(FluidKernels, GuoSourceMomentsD2Q9) {
  guo_source_moments<lattice::D2Q9>();
}
TEST(FluidKernels, GuoSourceMomentsD3Q19) {
  guo_source_moments<lattice::D3Q19>();
}

template <class L, class Coll>
void collision_invariants(const Coll& coll) {
  // a non-equilibrium state: equilibrium plus a perturbation with zero mass
  const double rho = 1.02, u0[3] = {0.03, -0.01, L::D == 3 ? 0.02 : 0.0};
  double f[L::Q], ft[L::Q], fo[L::Q];
  equilibrium<L>(rho, u0, 1.0, f);
  for (int i = 1; i < L::Q; ++i) f[i] += 1e-3 * std::sin(1.7 * i) * L::w[i];
  for (int i = 0; i < L::Q; ++i) ft[i] = f[i] - L::w[i];
  const double G[3] = {2e-5, -1e-5, L::D == 3 ? 3e-6 : 0.0};
  PorousCell<double> p;
  collide<L, Coll, Feature::kForce>(ft, fo, coll, G, p);
  for (int i = 0; i < L::Q; ++i) fo[i] += L::w[i];
  const auto mi = moments_of<L>(f), mo = moments_of<L>(fo);
  EXPECT_NEAR(mo.m0, mi.m0, 1e-15);                                                      // mass
  for (int a = 0; a < L::D; ++a) EXPECT_NEAR(mo.m1[a], mi.m1[a] + mi.m0 * G[a], 1e-16);  // + F
}

TEST(FluidKernels, CollisionConservesMassAndAddsForce) {
  collision_invariants<lattice::D2Q9>(Bgk{1 / 0.7});
  collision_invariants<lattice::D2Q9>(Trt::from_tau_magic(0.7, 3.0 / 16));
  collision_invariants<lattice::D3Q19>(Bgk{1 / 0.9});
  collision_invariants<lattice::D3Q19>(Trt::from_tau_magic(0.9, 0.25));
}

TEST(FluidKernels, TrtWithEqualRatesIsBgk) {
  using L = lattice::D3Q19;
  const double rho = 0.98, u0[3] = {0.01, 0.02, -0.03};
  double f[L::Q], a[L::Q], b[L::Q];
  equilibrium<L>(rho, u0, 1.0, f);
  for (int i = 0; i < L::Q; ++i) f[i] += 1e-3 * std::cos(0.9 * i) * L::w[i] - L::w[i];
  const double G[3] = {1e-5, 0, 2e-5};
  PorousCell<double> p;
  collide<L, Bgk, Feature::kForce>(f, a, Bgk{1 / 0.8}, G, p);
  collide<L, Trt, Feature::kForce>(f, b, Trt{1 / 0.8, 1 / 0.8}, G, p);
  for (int i = 0; i < L::Q; ++i) EXPECT_NEAR(a[i], b[i], 1e-16);
}

TEST(FluidKernels, TrtMagicParameter) {
  const Trt t = Trt::from_tau_magic(0.8, 3.0 / 16);
  EXPECT_NEAR((1 / t.omega_p - 0.5) * (1 / t.omega_m - 0.5), 3.0 / 16, 1e-15);
}

TEST(FluidKernels, GuoZhaoImplicitVelocity) {
  // u solves u = v − (lin/2) u − (quad/2)|u| u exactly (physics.md §3.2), for any stiffness
  for (double lin : {0.0, 0.3, 50.0, 1e4})
    for (double quad : {0.0, 0.5, 20.0}) {
      const double v = 0.013;
      const double u = v * porous_velocity_factor(v, lin, quad);
      EXPECT_NEAR(u + 0.5 * lin * u + 0.5 * quad * std::abs(u) * u, v, 1e-15);
      EXPECT_GE(u, 0.0);
      EXPECT_LE(u, v);
    }
}

TEST(FluidKernels, SimdMatchesScalar) {
  using L = lattice::D3Q19;
  constexpr int W = simd::kWidth;
  double fs[W][L::Q];
  for (int l = 0; l < W; ++l) {
    const double u0[3] = {0.01 * l, -0.02, 0.005 * l};
    double feq[L::Q];
    equilibrium<L>(1.0 + 0.001 * l, u0, 1.0, feq);
    for (int i = 0; i < L::Q; ++i) fs[l][i] = feq[i] - L::w[i] + 1e-4 * std::sin(i + l);
  }
  simd::VecD fv[L::Q], ov[L::Q];
  for (int i = 0; i < L::Q; ++i)
    for (int l = 0; l < W; ++l) fv[i][l] = fs[l][i];
  const double G[3] = {1e-5, 2e-6, 0};
  PorousCell<simd::VecD> pv;
  pv.eps = simd::splat<simd::VecD>(0.7);
  pv.lin = simd::splat<simd::VecD>(0.2);
  pv.quad = simd::splat<simd::VecD>(0.1);
  const Trt t = Trt::from_tau_magic(0.7, 3.0 / 16);
  collide<L, Trt, Feature::kPorous>(fv, ov, t, G, pv);
  for (int l = 0; l < W; ++l) {
    double o[L::Q];
    collide<L, Trt, Feature::kPorous>(fs[l], o, t, G, PorousCell<double>{0.7, 0.2, 0.1});
    for (int i = 0; i < L::Q; ++i) EXPECT_EQ(o[i], ov[i][l]) << "lane " << l << " i " << i;
  }
}

}  // namespace
}  // namespace lbdem::fluid
