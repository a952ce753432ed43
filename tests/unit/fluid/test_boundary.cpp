// Boundary recipes: Bouzidi q for the pipe, Bouzidi coefficients, NEQ extrapolation.
#include <gtest/gtest.h>

#include <cmath>

#include "lbdem/fluid/analytic.hpp"
#include "lbdem/fluid/boundary.hpp"
#include "lbdem/fluid/forcing.hpp"
#include "lbdem/lattice/d2q9.hpp"
#include "lbdem/lattice/d3q19.hpp"

namespace lbdem::fluid {
namespace {

TEST(FluidBoundary, PipeLinkFractionLiesOnTheWall) {
  using L = lattice::D3Q19;
  const double R = 7.3;
  int cut = 0;
  for (int j = 0; j < 16; ++j)
    for (int k = 0; k < 16; ++k) {
      const double eta = j + 0.5 - 8, zeta = k + 0.5 - 8;
      if (eta * eta + zeta * zeta >= R * R) continue;
      for (int i = 1; i < L::Q; ++i) {
        const double ye = eta + L::c[i][1], ze = zeta + L::c[i][2];
        if (ye * ye + ze * ze < R * R) continue;  // link not cut
        const double q = analytic::pipe_link_q(eta, zeta, L::c[i][1], L::c[i][2], R);
        ASSERT_GT(q, 0.0);
        ASSERT_LE(q, 1.0);
        const double yw = eta + q * L::c[i][1], zw = zeta + q * L::c[i][2];
        EXPECT_NEAR(std::sqrt(yw * yw + zw * zw), R, 1e-12);
        ++cut;
      }
    }
  EXPECT_GT(cut, 100);
  EXPECT_EQ(analytic::pipe_link_q(0.5, 0.5, 0, 0, R), 0.0);  // axial links are never cut
}

TEST(FluidBoundary, BouzidiCoefficients) {
  for (double q : {0.01, 0.25, 0.4999, 0.5, 0.75, 1.0}) {
    const auto b = bouzidi(q);
    EXPECT_NEAR(b.ca + b.cb, 1.0, 1e-15);  // a constant state is reproduced
  }
  EXPECT_DOUBLE_EQ(bouzidi(0.5).ca, 1.0);  // halfway bounce-back
  EXPECT_DOUBLE_EQ(bouzidi(0.5).cb, 0.0);
  EXPECT_NEAR(bouzidi(0.49999999).ca, 1.0, 1e-7);  // continuous at q = 1/2
}

template <class L>
void neq_reconstruction() {
  // inner neighbour: equilibrium at (ρ1, u1) plus a non-equilibrium part
  const double rho1 = 1.004, u1[3] = {0.02, 0.003, L::D == 3 ? -0.002 : 0.0};
  const double G[3] = {1e-5, 0, 0};
  double feq1[L::Q], f1[L::Q], neq[L::Q];
  (void)u1;
  // post-collision state: Σ c f* = ρu + ρG/2
  const double ushift[3] = {u1[0] + 0.5 * G[0], u1[1] + 0.5 * G[1], u1[2] + 0.5 * G[2]};
  equilibrium<L>(rho1, ushift, 1.0, feq1);
  for (int i = 0; i < L::Q; ++i) {
    neq[i] = 1e-4 * L::w[i] * ((i % 3) - 1.0);
    f1[i] = feq1[i] + neq[i];
  }
  double rho_n, jn[3];  // the neighbour's (post-collision) moments
  moments<L>(f1, rho_n, jn[0], jn[1], jn[2]);
  double un[3];
  for (int a = 0; a < 3; ++a) un[a] = jn[a] / rho_n - 0.5 * G[a];
  // velocity inlet: ρ from the neighbour, u imposed (Σ c f* = ρ(u + G/2)), neq copied
  const double ub[3] = {0.015, 0.0, 0.0};
  double fb[L::Q];
  neq_extrapolation<L>(f1, G, true, ub, 1.0, fb);
  double rho, j[3];
  moments<L>(fb, rho, j[0], j[1], j[2]);
  EXPECT_NEAR(rho, rho_n, 1e-14);
  for (int a = 0; a < L::D; ++a) EXPECT_NEAR(j[a], rho_n * (ub[a] + 0.5 * G[a]), 1e-14);
  // the non-equilibrium part is the neighbour's: f_b − f^eq(ρ_b, u_b) = f_1 − f^eq(ρ_1, u_1)
  double eb[L::Q], en[L::Q];
  equilibrium<L>(rho_n, ub, 1.0, eb);
  equilibrium<L>(rho_n, un, 1.0, en);
  for (int i = 0; i < L::Q; ++i) EXPECT_NEAR(fb[i] - eb[i], f1[i] - en[i], 1e-15);
  // pressure outlet: ρ imposed, u copied
  neq_extrapolation<L>(f1, G, false, ub, 0.997, fb);
  moments<L>(fb, rho, j[0], j[1], j[2]);
  EXPECT_NEAR(rho, 0.997, 1e-14);
  for (int a = 0; a < L::D; ++a) EXPECT_NEAR(j[a], 0.997 * un[a] + rho_n * 0.5 * G[a], 1e-14);
}

TEST(FluidBoundary, NeqExtrapolationD2Q9) {
  neq_reconstruction<lattice::D2Q9>();
}
TEST(FluidBoundary, NeqExtrapolationD3Q19) {
  neq_reconstruction<lattice::D3Q19>();
}

}  // namespace
}  // namespace lbdem::fluid
