// Contact kernels against their closed forms (physics.md §4.3 table, §4.4-4.6, §6).
#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "lbdem/dem/contact/contact_law.hpp"
#include "lbdem/dem/walls/walls.hpp"

using namespace lbdem;
using namespace lbdem::dem;
using namespace lbdem::dem::contact;

namespace {
const Real kR = 2.5e-6, kE = 6.5e6, kGamma = 8.29e-5;
}

TEST(JkrKernel, Constants) {
  const auto c = jkr_constants(kR, kE, kGamma);
  EXPECT_NEAR(c.F_c, 3 * kPi * kGamma * kR, 1e-12 * c.F_c);
  EXPECT_NEAR(c.a0, std::cbrt(9 * kPi * kGamma * kR * kR / kE), 1e-12 * c.a0);
  EXPECT_NEAR(c.delta_c, c.a0 * c.a0 / (2 * std::cbrt(6.0) * kR), 1e-12 * c.delta_c);
  // Work-of-adhesion form: δ_c = (3/4)(π² w² R/E²)^{1/3} with w = 2γ.
  const Real w = 2 * kGamma;
  EXPECT_NEAR(c.delta_c, 0.75 * std::cbrt(kPi * kPi * w * w * kR / (kE * kE)), 1e-12 * c.delta_c);
  // physics.md §1.4 table row φ = 1500: F_c = 1.95e-9 N, a0 = 1.3e-7 m, δ_c = 1.9e-9 m.
  EXPECT_NEAR(c.F_c, 1.95e-9, 0.01e-9);
  EXPECT_NEAR(c.a0, 1.3e-7, 0.05e-7);
  EXPECT_NEAR(c.delta_c, 1.9e-9, 0.05e-9);
}

TEST(JkrKernel, SpecialPoints) {
  // physics.md §4.3 table: (x, δ/δc, F/Fc).
  struct Row {
    Real x, d, f;
  };
  const Row rows[] = {
      {1.0, 2.0 / 3.0 * std::cbrt(6.0), 0.0},
      {std::cbrt(4.0 / 9.0), 0.0, -8.0 / 9.0},
      {std::cbrt(0.25), -1.0 / std::cbrt(9.0), -1.0},
      {std::cbrt(1.0 / 36.0), -1.0, -5.0 / 9.0},
  };
  for (const auto& r : rows) {
    EXPECT_NEAR(jkr_overlap_ratio(r.x), r.d, 1e-12) << r.x;
    EXPECT_NEAR(jkr_force_ratio(r.x), r.f, 1e-12) << r.x;
  }
  EXPECT_NEAR(kJkrLoadPulloffRatio, -0.48075, 1e-5);
  // Classical form F = 4Ea³/(3R) - sqrt(16πγEa³) at a = a0/2.
  const auto c = jkr_constants(kR, kE, kGamma);
  const Real a = 0.5 * c.a0;
  const Real F = 4 * kE * a * a * a / (3 * kR) - std::sqrt(16 * kPi * kGamma * kE * a * a * a);
  EXPECT_NEAR(jkr_force(a, c), F, 1e-12 * c.F_c);
  const Real delta = a * a / kR - 2 * std::sqrt(kPi * kGamma * a / kE);
  EXPECT_NEAR(jkr_overlap_ratio(0.5) * c.delta_c, delta, 1e-12 * c.delta_c);
}

TEST(JkrKernel, InversionRoundTrip) {
  const auto c = jkr_constants(kR, kE, kGamma);
  // δ → a → δ over δ/δc in [-1, 1e4] (log-spaced positive side), with and without warm start.
  double worst = 0;
  for (int k = 0; k <= 2000; ++k) {
    const Real D = k < 1000 ? -1.0 + k * 1e-3 : std::pow(10.0, -3.0 + 7.0 * (k - 1000) / 1000.0);
    const Real delta = D * c.delta_c;
    for (Real guess : {0.0, 0.5 * c.a0, 2.0 * c.a0}) {
      const Real a = jkr_contact_radius(delta, c, guess);
      const Real back = jkr_overlap_ratio(a / c.a0) * c.delta_c;
      worst = std::max(worst, std::fabs(back - delta) / (c.delta_c * std::max(1.0, std::fabs(D))));
      EXPECT_GE(a / c.a0, std::cbrt(1.0 / 36.0) * (1 - 1e-12));
    }
  }
  EXPECT_LT(worst, 1e-12);
  // a → δ → a on the stable branch away from the double root.
  double worst_a = 0;
  for (int k = 0; k <= 1000; ++k) {
    const Real x = std::cbrt(1.0 / 36.0) * 1.01 + k * 0.05;
    const Real a = x * c.a0;
    const Real back = jkr_contact_radius(jkr_overlap_ratio(x) * c.delta_c, c, 0.0);
    worst_a = std::max(worst_a, std::fabs(back - a) / a);
  }
  EXPECT_LT(worst_a, 1e-12);
}

TEST(JkrKernel, StiffnessIsTheForcesSlope) {
  // dF/dδ against a central difference of F(δ) along the stable branch (relative step 1e-6 of
  // δ_c: truncation ~1e-12 relative, round-off ~1e-10), and zero where the branch turns (s³ = 1/2,
  // the load-controlled pull-off at δ = -3^{-2/3} δ_c).
  const auto c = jkr_constants(kR, kE, kGamma);
  for (const Real r : {-0.45, -0.347, 0.0, 0.5, 1.0, 3.0}) {
    const Real delta = r * c.delta_c, h = 1e-6 * c.delta_c;
    const Real Fp = jkr_force(jkr_contact_radius(delta + h, c, 0), c);
    const Real Fm = jkr_force(jkr_contact_radius(delta - h, c, 0), c);
    const Real k = jkr_stiffness_s(jkr_root_s(delta, c, 0), c);
    EXPECT_NEAR(k, (Fp - Fm) / (2 * h), 1e-7 * c.F_c / c.delta_c) << "δ/δ_c = " << r;
  }
  EXPECT_NEAR(jkr_stiffness_s(std::cbrt(0.5), c), 0.0, 1e-12 * c.F_c / c.delta_c);
}

TEST(JkrKernel, CycleEnergyAndStickingVelocity) {
  // ΔE = 0.9355 F_c δ_c, V_s = 1.368 sqrt(F_c δ_c/m*) (physics.md §4.3).
  const Real r = jkr_cycle_energy_ratio(std::cbrt(1.0 / 36.0));
  EXPECT_NEAR(r, 0.9355, 5e-5);
  // Cross-check by quadrature of F dδ from -δ_c to 0.
  const int n = 200000;
  Real q = 0;
  const Real x0 = std::cbrt(1.0 / 36.0), x1 = std::cbrt(4.0 / 9.0);
  for (int i = 0; i < n; ++i) {
    const Real xa = x0 + (x1 - x0) * i / n, xb = x0 + (x1 - x0) * (i + 1) / n;
    const Real xm = 0.5 * (xa + xb);
    q += -jkr_force_ratio(xm) * (jkr_overlap_ratio(xb) - jkr_overlap_ratio(xa));
  }
  EXPECT_NEAR(r, q, 1e-8);
  const auto c = jkr_constants(kR, kE, kGamma);
  const Real m = 6.8e-13;
  EXPECT_NEAR(jkr_sticking_velocity(c, m, x0), 1.368 * std::sqrt(c.F_c * c.delta_c / m),
              1e-3 * jkr_sticking_velocity(c, m, x0));
}

TEST(HertzKernel, ForceAndCollisionTime) {
  const Real delta = 1e-8;
  const Real a = hertz_contact_radius(delta, kR);
  EXPECT_NEAR(hertz_force(a, kR, kE), 4.0 / 3.0 * kE * std::sqrt(kR) * std::pow(delta, 1.5),
              1e-12 * hertz_force(a, kR, kE));
  // 2.8683 (physics.md rounds to 2.87).
  const Real tc = hertz_collision_time(1.0, 1.0, 1.0, 1.0);
  EXPECT_NEAR(tc, 2.8683, 1e-4);
}

TEST(DampingKernel, TsujiAlpha) {
  EXPECT_NEAR(tsuji_alpha(1.0), 3e-4, 1e-12);
  EXPECT_NEAR(tsuji_alpha(0.0), 1.2728, 1e-12);
  EXPECT_NEAR(tsuji_eta(2.0, 3.0, 4.0, 5.0), 2.0 * std::sqrt(3.0 * 4.0 / 3.0 * 4.0 * 5.0), 1e-12);
}

TEST(WallKernel, SphereCylinder) {
  // physics.md §6: R* = r R_c/(R_c - r), δ = ρ + r - R_c; static force to 1e-12.
  Wall w;
  w.kind = Wall::Kind::kCylinder;
  w.yc = 1e-4, w.zc = 1e-4, w.radius = 1.25e-4;
  const Real r = 5e-6;
  const V3 x{3e-5, 1e-4 + 0.6 * (1.25e-4 - r + 2e-9), 1e-4 - 0.8 * (1.25e-4 - r + 2e-9)};
  const auto g = wall_geometry(w, x, r);
  EXPECT_NEAR(g.delta, 2e-9, 1e-12 * 1.25e-4);
  EXPECT_NEAR(g.R_eff, r * 1.25e-4 / (1.25e-4 - r), 1e-12 * r);
  EXPECT_NEAR(g.n.y, 0.6, 1e-12);
  EXPECT_NEAR(g.n.z, -0.8, 1e-12);
  const auto k = jkr_constants(g.R_eff, kE, kGamma);
  const Real a = jkr_contact_radius(g.delta, k, 0);
  EXPECT_NEAR(jkr_overlap_ratio(a / k.a0) * k.delta_c, g.delta, 1e-12 * k.delta_c);
  // Flat wall: R* = r, δ = r - distance.
  Wall p{Wall::Kind::kPlane, 1, 0.0, +1.0, 0, 0, 0};
  const auto gp = wall_geometry(p, V3{1e-5, r - 3e-9, 0}, r);
  EXPECT_NEAR(gp.delta, 3e-9, 1e-20);
  EXPECT_EQ(gp.n.y, -1.0);
  EXPECT_EQ(gp.R_eff, r);
}

namespace {
ContactGeom head_on(Real delta, const JkrConstants& k) {
  ContactGeom g;
  g.n = V3{1, 0, 0};
  g.delta = delta;
  g.R = kR;
  g.m = 1e-12;
  g.r_i = g.r_j = 2 * kR;
  g.jkr = k;
  return g;
}
}  // namespace

TEST(ContactLaw, JkrHysteresis) {
  using S = Slots<true, false, false, false, false>;
  ContactMaterial mat;
  mat.E = kE;
  mat.gamma = kGamma;
  const auto k = jkr_constants(kR, kE, kGamma);
  ContactHistory h;
  ContactOut o;
  // Approach: nothing until δ = 0, then -8/9 F_c.
  EXPECT_FALSE(evaluate_contact<S>(head_on(-0.5 * k.delta_c, k), mat, h, 1e-9, o));
  EXPECT_FALSE(h.active);
  ASSERT_TRUE(evaluate_contact<S>(head_on(0.0, k), mat, h, 1e-9, o));
  EXPECT_NEAR(o.F_ne, -8.0 / 9.0 * k.F_c, 1e-12 * k.F_c);
  EXPECT_NEAR(o.F_i.x, -o.F_n, 1e-30);  // attraction pulls i towards j (+x)
  // Separation: persists beyond δ = 0 down to -δ_c (F = -5/9 F_c there), then breaks.
  ASSERT_TRUE(evaluate_contact<S>(head_on(-0.999 * k.delta_c, k), mat, h, 1e-9, o));
  EXPECT_TRUE(h.active);
  ASSERT_TRUE(evaluate_contact<S>(head_on(-k.delta_c * (1 - 1e-11), k), mat, h, 1e-9, o));
  EXPECT_NEAR(o.F_ne, -5.0 / 9.0 * k.F_c, 1e-4 * k.F_c);
  EXPECT_FALSE(evaluate_contact<S>(head_on(-k.delta_c, k), mat, h, 1e-9, o));
  EXPECT_FALSE(h.active);
  // LAMMPS rule: breaks at -0.4807 δ_c, where F = -F_c.
  mat.break_ratio = kJkrLoadPulloffRatio;
  ASSERT_TRUE(evaluate_contact<S>(head_on(0.0, k), mat, h, 1e-9, o));
  ASSERT_TRUE(evaluate_contact<S>(head_on(0.48 * -k.delta_c, k), mat, h, 1e-9, o));
  EXPECT_NEAR(o.F_ne, -k.F_c, 1e-5 * k.F_c);
  EXPECT_FALSE(evaluate_contact<S>(head_on(0.481 * -k.delta_c, k), mat, h, 1e-9, o));
}

TEST(ContactLaw, CoulombLimitAdhesive) {
  using S = Slots<true, false, true, false, false>;
  ContactMaterial mat;
  mat.E = kE;
  mat.G = 2e6;
  mat.gamma = kGamma;
  mat.mu = 0.3;
  const auto k = jkr_constants(kR, kE, kGamma);
  ContactHistory h;
  ContactOut o;
  ContactGeom g = head_on(0.5 * k.delta_c, k);
  g.v_rel = V3{0, 1e-2, 0};  // pure sliding along y
  Real Fmax = 0;
  for (int i = 0; i < 2000; ++i) {
    ASSERT_TRUE(evaluate_contact<S>(g, mat, h, 1e-9, o));
    Fmax = std::max(Fmax, o.F_t);
  }
  const Real Fcrit = 0.3 * std::fabs(o.F_ne + 2 * k.F_c);
  EXPECT_NEAR(Fmax, Fcrit, 1e-12 * Fcrit);
  // Tangential force opposes the slip of i relative to j; torques on i and j: r n × F_t.
  EXPECT_LT(o.F_i.y, 0);
  EXPECT_NEAR(o.T_i.z, g.r_i * o.F_i.y, 1e-12 * std::fabs(g.r_i * o.F_i.y));
}

TEST(ContactLaw, RollingObjectivityAndCap) {
  using S = Slots<true, false, false, true, true>;
  ContactMaterial mat;
  mat.E = kE;
  mat.G = 2e6;
  mat.gamma = kGamma;
  mat.mu = 0.3;
  mat.xi_r_crit = 1e-9;
  const auto k = jkr_constants(kR, kE, kGamma);
  ContactHistory h;
  ContactOut o;
  ContactGeom g = head_on(0.3 * k.delta_c, k);
  g.w_rel = V3{0, 0, 0};  // rigid co-rotation: ω_i = ω_j
  for (int i = 0; i < 100; ++i) evaluate_contact<S>(g, mat, h, 1e-9, o);
  EXPECT_EQ(o.T_i.x, 0.0);
  EXPECT_EQ(o.T_i.y, 0.0);
  EXPECT_EQ(o.T_i.z, 0.0);
  // Relative rolling about z: torque opposes it and saturates at k_R ξ_crit.
  g.w_rel = V3{0, 0, 1e3};
  for (int i = 0; i < 20000; ++i) evaluate_contact<S>(g, mat, h, 1e-9, o);
  const Real x = o.a / k.a0;
  const Real kr = 4 * k.F_c * x * std::sqrt(x);
  EXPECT_LT(o.T_i.z, 0);
  EXPECT_NEAR(o.T_i.z, -kr * 1e-9, 1e-9 * kr * 1e-9);
  EXPECT_NEAR(o.T_j.z, -o.T_i.z, 1e-30);
  // Twisting: spin about n saturates at (2/3) a μ |F_ne + 2F_c|.
  ContactHistory h2;
  g.w_rel = V3{1e3, 0, 0};
  for (int i = 0; i < 20000; ++i) evaluate_contact<S>(g, mat, h2, 1e-9, o);
  const Real Mcrit = 2.0 / 3.0 * o.a * 0.3 * std::fabs(o.F_ne + 2 * k.F_c);
  EXPECT_NEAR(o.T_i.x, -Mcrit, 1e-9 * Mcrit);
}

TEST(ContactLaw, HertzNoAdhesion) {
  using S = Slots<false, true, false, false, false>;
  ContactMaterial mat;
  mat.E = kE;
  mat.alpha = tsuji_alpha(0.5);
  ContactHistory h;
  ContactOut o;
  ContactGeom g = head_on(-1e-12, {});
  EXPECT_FALSE(evaluate_contact<S>(g, mat, h, 1e-9, o));
  g.delta = 1e-8;
  g.v_rel = V3{1e-3, 0, 0};  // approaching
  ASSERT_TRUE(evaluate_contact<S>(g, mat, h, 1e-9, o));
  const Real a = std::sqrt(kR * 1e-8);
  EXPECT_NEAR(o.F_ne, 4.0 / 3.0 * kE * a * a * a / kR, 1e-12 * o.F_ne);
  EXPECT_NEAR(o.F_n - o.F_ne, tsuji_eta(mat.alpha, 1e-12, kE, a) * 1e-3, 1e-12 * o.F_n);
}

// SJKR (LIGGGHTS's cohesion sjkr): the intersection area against the geometry of two spheres,
// the k of the same largest pull against a numerical maximum of the exact law, and the law's
// values (no force apart: no hysteresis).
TEST(SjkrKernel, AreaIsTheIntersectionCircle) {
  // Two spheres: the intersection plane lies x = (d² + r_i² − r_j²)/(2d) from centre i, and
  // the circle's radius is a² = r_i² − x².
  for (const auto& [ri, rj, delta] :
       {std::tuple{5e-6, 5e-6, 1e-8}, std::tuple{5e-6, 3e-6, 2e-7}, std::tuple{2e-6, 7e-6, 4e-8}}) {
    const Real d = ri + rj - delta, x = (d * d + ri * ri - rj * rj) / (2 * d);
    const Real A = kPi * (ri * ri - x * x);
    EXPECT_NEAR(sjkr_area(delta, ri, rj, ri * rj / (ri + rj)), A, 1e-7 * A) << ri << " " << rj;
  }
  // A sphere on a plane: a² = r² − (r − δ)².
  const Real r = 5e-6, delta = 3e-8;
  EXPECT_NEAR(sjkr_area(delta, r, 0, r), kPi * (r * r - (r - delta) * (r - delta)),
              1e-7 * kPi * 2 * r * delta);
  EXPECT_EQ(sjkr_area(-1e-12, r, r, 0.5 * r), 0.0);
  EXPECT_EQ(sjkr_area(0.0, r, 0, r), 0.0);
}

TEST(SjkrKernel, LargestPullIsJkrPulloff) {
  // φ = 15, 1500, 15000 with the paper's E* (γ = φρU²R*, physics.md §1.4). The mapping uses
  // A ≈ 2πR*δ; the exact area of two equal spheres, π(2R*δ − δ²/4), lowers the peak by
  // kπδ_m²/4 to first order (envelope theorem), a relative 3δ_m/(8R*): the numerical maximum
  // of the exact law must sit there, within 20 %.
  for (Real gamma : {8.29e-7, 8.29e-5, 8.29e-4}) {
    const Real k = sjkr_k_matching_pulloff(kR, kE, gamma);
    const Real F_c = 3 * kPi * gamma * kR, dm = sjkr_peak_overlap(k, kR, kE);
    EXPECT_NEAR(sjkr_max_pull(k, kR, kE), F_c, 1e-12 * F_c);
    auto pull = [&](Real d) {  // attraction of the exact law, equal spheres r = 2R*
      return k * sjkr_area(d, 2 * kR, 2 * kR, kR) - hertz_force(std::sqrt(kR * d), kR, kE);
    };
    Real lo = 0.2 * dm, hi = 3 * dm;  // golden-section search of the single peak
    const Real g = 0.5 * (std::sqrt(5.0) - 1);
    for (int it = 0; it < 200; ++it) {
      const Real a = hi - g * (hi - lo), b = lo + g * (hi - lo);
      if (pull(a) > pull(b))
        hi = b;
      else
        lo = a;
    }
    const Real F_max = pull(0.5 * (lo + hi)), predicted = 3 * dm / (8 * kR);
    const Real rel = (F_c - F_max) / F_c;
    EXPECT_NEAR(0.5 * (lo + hi) / dm, 1.0, 0.01) << gamma;
    EXPECT_GT(rel, 0.8 * predicted) << gamma;
    EXPECT_LT(rel, 1.2 * predicted) << gamma;
    // zero load at δ_eq = (9/4) δ_m for the small-overlap area: the exact law is left with
    // the area's δ²/4 term there, −kπδ_eq²/4
    const Real de = sjkr_equilibrium_overlap(k, kR, kE);
    EXPECT_NEAR(pull(de), -k * kPi * de * de / 4, 1e-6 * k * kPi * de * de / 4) << gamma;
  }
}

TEST(ContactLaw, SjkrForceAndNoHysteresis) {
  using S = Slots<false, true, false, false, false>;
  ContactMaterial mat;
  mat.E = kE;
  mat.alpha = tsuji_alpha(0.5);
  mat.k_coh = sjkr_k_matching_pulloff(kR, kE, kGamma);
  ContactHistory h;
  ContactOut o;
  ContactGeom g = head_on(2e-9, {});
  ASSERT_TRUE(evaluate_contact<S>(g, mat, h, 1e-9, o));
  const Real a = std::sqrt(kR * 2e-9);
  const Real F_H = 4.0 / 3.0 * kE * a * a * a / kR;
  const Real A = sjkr_area(2e-9, g.r_i, g.r_j, kR);
  EXPECT_NEAR(o.F_ne, F_H - mat.k_coh * A, 1e-12 * F_H);
  EXPECT_LT(o.F_ne, 0.0);  // attractive at small overlap
  EXPECT_NEAR(o.a, a, 1e-15);
  // Apart, no force, at once: the contact that was active ends at δ < 0 (JKR holds to −δ_c).
  g.delta = -1e-15;
  EXPECT_FALSE(evaluate_contact<S>(g, mat, h, 1e-9, o));
  EXPECT_EQ(h.active, 0);
}

namespace {
/// ∫ w(δ) F(δ(t)) dt by midpoint quadrature for δ moving linearly from d0 to d1 at rate
/// dδ/dt = v, along the stable branch (elastic JKR force, warm-started root per node).
template <class W>
Real jkr_path_quadrature(const JkrConstants& c, Real d0, Real d1, Real v, W weight) {
  const int n = 200000;
  Real q = 0, a = 0;
  for (int i = 0; i < n; ++i) {
    const Real d = d0 + (d1 - d0) * (i + 0.5) / n;
    a = jkr_contact_radius(d, c, a);
    q += weight(d) * jkr_force(a, c);
  }
  return q * (d1 - d0) / n / v;
}

/// ∫ F dt over that path: the impulse.
Real jkr_impulse_quadrature(const JkrConstants& c, Real d0, Real d1, Real v) {
  return jkr_path_quadrature(c, d0, d1, v, [](Real) { return Real(1); });
}

/// ∫ (t1 - t) F dt over that path (t1 its end): the displacement moment.
Real jkr_moment_quadrature(const JkrConstants& c, Real d0, Real d1, Real v) {
  return jkr_path_quadrature(c, d0, d1, v, [&](Real d) { return (d1 - d) / v; });
}

/// Head-on contact along x at overlap `delta`, approach speed v (negative: separating).
ContactGeom head_on(const JkrConstants& c, Real delta, Real v) {
  ContactGeom g;
  g.n = V3{1, 0, 0};
  g.delta = delta;
  g.v_rel = V3{v, 0, 0};
  g.R = kR, g.m = 6.8e-13, g.jkr = c;
  return g;
}
}  // namespace

TEST(JkrKernel, WorkRatioIsTheForceIntegral) {
  // ∫ F dδ between two points of the stable branch, against quadrature.
  const int n = 200000;
  const Real xa = 0.3, xb = 1.4;
  Real q = 0;
  for (int i = 0; i < n; ++i) {
    const Real x0 = xa + (xb - xa) * i / n, x1 = xa + (xb - xa) * (i + 1) / n;
    q += jkr_force_ratio(0.5 * (x0 + x1)) * (jkr_overlap_ratio(x1) - jkr_overlap_ratio(x0));
  }
  EXPECT_NEAR(jkr_work_ratio(xa, xb), q, 1e-8);
  EXPECT_NEAR(jkr_work_ratio(xb, xa), -q, 1e-8);
}

TEST(JkrKernel, OnsetEventGivesTheImpulseOfThePartInContact) {
  // A pair that touched after the part s of the step: the evaluation's force F' makes the
  // step's share dt/2·F' + (the next half kick's dt/2·F') carry the exact elastic impulse of
  // the part in contact plus the next half kick's dt/2·F(δ^{n+1}) (no damping here), plus the
  // first half X of the displacement dipole; the next evaluation pays -X back.
  using S = Slots<true, false, false, false, false>;
  const auto c = jkr_constants(kR, kE, kGamma);
  // Fast enough that the force changes along the part in contact (δ^{n+1} up to 0.2 δ_c), so
  // that the moment's linear profile is tested, not only its constant part.
  const Real dt = 1e-8, v = 0.2 * c.delta_c / dt;
  ContactMaterial mat;
  mat.E = kE, mat.gamma = kGamma, mat.locate = true;
  for (Real s : {0.0, 0.3, 0.9}) {
    const ContactGeom g = head_on(c, (1 - s) * v * dt, v);
    ContactHistory h;
    ContactOut o;
    ASSERT_TRUE(evaluate_contact<S>(g, mat, h, dt, o));
    const Real a = jkr_contact_radius(g.delta, c, 0), F1 = jkr_force(a, c);
    const Real J = jkr_impulse_quadrature(c, 0.0, g.delta, v);  // contact part of this step
    // The dipole: X·dt² = ∫(t^{n+1} - t) F dt over the part in contact, with F taken linear in
    // t there. That profile is off by 2.4e-3 of M at δ^{n+1} = 0.2 δ_c (falling as δ²); the
    // weights 1/3, 1/6 swapped would be off by 4 %.
    const Real M = jkr_moment_quadrature(c, 0.0, g.delta, v);
    const Real X = -static_cast<Real>(h.pending);
    EXPECT_NEAR(X * dt * dt, M, 1e-2 * std::fabs(M)) << "s=" << s;
    EXPECT_LT(X, 0);  // attractive: the pair is pulled in, as the -8/9 F_c of the touch does
    // o.F_n·dt = J (this step) + dt/2·F1 (the next step's first half kick) + X·dt.
    EXPECT_NEAR(o.F_n * dt, J + 0.5 * dt * F1 + X * dt, 1e-6 * c.F_c * dt) << "s=" << s;
    EXPECT_EQ(h.active, 1);
    // The next evaluation (the pair moved on by v·dt) adds -X to its force once.
    ContactGeom g2 = g;
    g2.delta += v * dt;
    ContactOut o2;
    ASSERT_TRUE(evaluate_contact<S>(g2, mat, h, dt, o2));
    EXPECT_NEAR(o2.F_n, o2.F_ne - X, 1e-12 * c.F_c) << "s=" << s;
    EXPECT_EQ(h.pending, 0.0f);
  }
  // Off: the plain evaluation; a particle placed in contact (δ > v dt): nothing corrected.
  for (bool locate : {false, true}) {
    mat.locate = locate;
    const ContactGeom g = head_on(c, locate ? 2 * v * dt : 0.5 * v * dt, v);
    ContactHistory h;
    ContactOut o;
    ASSERT_TRUE(evaluate_contact<S>(g, mat, h, dt, o));
    const Real F = jkr_force(jkr_contact_radius(g.delta, c, 0), c);
    EXPECT_NEAR(o.F_n, F, 1e-12 * std::fabs(F));
  }
}

TEST(JkrKernel, BreakEventOwesTheImpulseUpToTheBreak) {
  // A contact at δ^n (contact radius a_n) separating past δ_b = -δ_c within the step: the
  // evaluation returns F' with dt·F' = ∫_{t_n}^{t_b} F dt - dt/2·F^n, and no contact remains.
  using S = Slots<true, false, false, false, false>;
  const auto c = jkr_constants(kR, kE, kGamma);
  const Real dt = 1e-8;
  ContactMaterial mat;
  mat.E = kE, mat.gamma = kGamma, mat.locate = true, mat.break_ratio = -1;
  const Real d_n = -0.9 * c.delta_c;
  const Real a_n = jkr_contact_radius(d_n, c, 0);
  for (Real s : {0.2, 0.7}) {
    const Real sep = (d_n + c.delta_c) / s;  // the overlap falls by this in the step
    const ContactGeom g = head_on(c, d_n - sep, -sep / dt);
    ContactHistory h;
    h.active = 1, h.a = a_n;
    ContactOut o;
    ASSERT_TRUE(evaluate_contact<S>(g, mat, h, dt, o));
    EXPECT_EQ(h.active, 0);
    const Real J = jkr_impulse_quadrature(c, d_n, -c.delta_c, -sep / dt);
    EXPECT_NEAR(o.F_n * dt, J - 0.5 * dt * jkr_force(a_n, c), 1e-4 * c.F_c * dt) << "s=" << s;
    EXPECT_NEAR(o.F_i.x, -o.F_n, 1e-30);
  }
  // Off: broken, nothing applied.
  mat.locate = false;
  const ContactGeom g = head_on(c, -1.1 * c.delta_c, -1e-3);
  ContactHistory h;
  h.active = 1, h.a = a_n;
  ContactOut o;
  EXPECT_FALSE(evaluate_contact<S>(g, mat, h, dt, o));
  EXPECT_EQ(h.active, 0);
}
