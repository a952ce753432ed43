// Exact linear drag in the velocity Verlet kicks (physics.md §4.2, §5.1, §5.7): the pure kick
// against its closed form, one particle in a uniform flow with gravity against the exact solution
// (τp/Δt = 10 and 0.1), the drag accumulators, the K = 0 path bit-identical to no hook, and
// 1 vs 2 threads bit-identical.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "lbdem/dem/contact/kernels/damping.hpp"
#include "lbdem/dem/counter_rng.hpp"
#include "lbdem/dem/dem_solver.hpp"
#include "lbdem/dem/drag_kick.hpp"

using namespace lbdem;
using namespace lbdem::dem;

namespace {

constexpr Real kEps = std::numeric_limits<Real>::epsilon();

/// Constant drag K, u on every particle (or a per-particle field), plus a constant added force.
class TestDrag : public ExternalForce {
 public:
  Real K = 0;    ///< kg/s; K_of_mass > 0 overrides: K = m / τ with τ = K_of_mass
  Real tau = 0;  ///< s, if > 0: K = m/τ per particle
  V3 u{};        ///< m/s
  V3 f_add{};    ///< N, added through add()
  bool drag_ = true;
  bool field = false;  ///< per-particle K, u from id and position (thread test)
  void add(const ParticleStore& p, Real, ForceArrays f) override {
    for (std::size_t i = 0; i < p.size(); ++i)
      f.fx[i] += f_add.x, f.fy[i] += f_add.y, f.fz[i] += f_add.z;
  }
  bool has_drag() const override { return drag_; }
  void drag(const ParticleStore& p, Real, DragArrays d) override {
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (field) {
        // τp from 0.3 to 30 DEM steps (set through tau = dt), u a smooth shear + swirl.
        const auto id = static_cast<std::uint64_t>(p.id[i]);
        const Real t = tau * (0.3 + 29.7 * counter_uniform(11, 1, id));
        d.K[i] = id % 13 == 0 ? 0.0 : p.m[i] / t;
        d.ux[i] = 0.05 * std::sin(2e5 * p.y[i]) + u.x;
        d.uy[i] = 0.03 * std::cos(1.5e5 * p.z[i]) + u.y;
        d.uz[i] = 0.02 * std::sin(1e5 * p.x[i]) + u.z;
      } else {
        d.K[i] = tau > 0 ? p.m[i] / tau : K;
        d.ux[i] = u.x, d.uy[i] = u.y, d.uz[i] = u.z;
      }
    }
  }
};

std::size_t slot_of(const ParticleStore& p, std::int64_t id) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id) return i;
  ADD_FAILURE() << "no particle " << id;
  return 0;
}

/// No contacts, no walls, a box much larger than the travel.
DemConfig free_config(int dim, Real dt, V3 g) {
  DemConfig c;
  c.dimension = dim;
  c.lo = {-1e-2, -1e-2, dim == 3 ? -1e-2 : 0.0};
  c.hi = {1e-2, 1e-2, dim == 3 ? 1e-2 : 0.0};
  c.choice = ContactChoice{false, false, false, false, false, false};
  c.dt = dt;
  c.skin = 1e-4;
  c.max_radius = 1e-3;  // only sets the (coarse) cell size
  c.gravity = g;
  return c;
}

constexpr Real kR = 5e-5, kRho = 2500, kTau = 1e-3;  // m, kg/m³, s (τp = m/K)
const V3 kU{2e-3, -1e-3, 5e-4}, kG{0.3, -9.81, 0.1}, kV0{-5e-3, 4e-3, 1e-3};

Real comp(V3 a, int c) {
  return c == 0 ? a.x : c == 1 ? a.y : a.z;
}

/// Exact solution of m dv/dt = m g + F_add + K (u − v): v∞ = u + (m g + F_add)/K.
struct Exact {
  V3 v0, vinf;
  Real tau;
  Real v(int c, Real t) const {
    return comp(vinf, c) + (comp(v0, c) - comp(vinf, c)) * std::exp(-t / tau);
  }
  Real x(int c, Real t) const {  // displacement
    return comp(vinf, c) * t - (comp(v0, c) - comp(vinf, c)) * tau * std::expm1(-t / tau);
  }
  Real a0(int c) const { return (comp(vinf, c) - comp(v0, c)) / tau; }  // dv/dt at 0
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// The pure kick.

TEST(DragKick, PhiAgainstSeriesForSmallArgument) {
  EXPECT_EQ(drag_phi(0.0), 1.0);
  for (Real a : {1e-300, 1e-30, 1e-16, 1e-12, 1e-9, 3e-7, 1e-5, 1e-4, 1e-3, 1e-2, 0.05, 0.1}) {
    // φ(a) = Σ_k (−a)^k / (k+1)!, in long double.
    long double s = 0, term = 1;
    for (int k = 0; k < 40; ++k) {
      s += term;
      term *= -static_cast<long double>(a) / (k + 2);
    }
    const Real ref = static_cast<Real>(s);
    EXPECT_LE(std::fabs(drag_phi(a) - ref), 1e-15 * ref) << "a=" << a;
  }
}

TEST(DragKick, PhiAgainstClosedFormForLargeArgument) {
  for (Real a : {0.5, 1.0, 2.0, 5.0, 10.0, 37.0, 100.0, 745.0, 1e5, 1e100, 1e300}) {
    const Real ref = (1 - std::exp(-a)) / a;
    EXPECT_LE(std::fabs(drag_phi(a) - ref), 1e-15 * ref) << "a=" << a;
  }
}

TEST(DragKick, HalfKickIsTheExponentialSolution) {
  // v' = v∞ + (v − v∞) e^{−a}, v∞ = u + F/K, a = K h/m, over a from 1e-8 to 1e3.
  for (int s = 0; s < 2000; ++s) {
    const Real m = 1e-12 * (1 + 9 * counter_uniform(3, 1, s));
    const Real h = 1e-8 * (1 + counter_uniform(3, 2, s));
    const Real a = std::pow(10.0, -8 + 11 * counter_uniform(3, 3, s));
    const Real K = a * m / h;
    const Real v = 0.1 * (counter_uniform(3, 4, s) - 0.5),
               u = 0.1 * (counter_uniform(3, 5, s) - 0.5);
    const Real F = 1e-9 * (counter_uniform(3, 6, s) - 0.5);
    const Real c = drag_kick_factor(K, h / m);
    const Real v1 = drag_kick(v, F, K, u, c);
    const long double vinf = static_cast<long double>(u) + static_cast<long double>(F) / K;
    const long double ae = static_cast<long double>(K) * (static_cast<long double>(h) / m);
    const long double ref = vinf + (v - vinf) * std::exp(-ae);
    const Real scale = std::fabs(v) + std::fabs(u) + std::fabs(static_cast<Real>(vinf));
    EXPECT_LE(std::fabs(v1 - static_cast<Real>(ref)), 8 * kEps * scale) << "a=" << a;
    // The impulse m(v' − v) − F h is the exact K h (u − v̄), v̄ = v∞ + (v − v∞) φ(a).
    const long double vbar = vinf + (v - vinf) * (-std::expm1(-ae) / ae);
    const long double Jref = static_cast<long double>(K) * h * (u - vbar);
    const Real J = drag_kick_impulse(m, v, v1, F, h);
    EXPECT_LE(std::fabs(J - static_cast<Real>(Jref)),
              16 * kEps * m * scale + 4 * kEps * std::fabs(F) * h);
  }
}

TEST(DragKick, PsiAgainstSeriesAndClosedForm) {
  // ψ(a) = (a − 1 + e^{−a})/a² = Σ_k (−a)^k/(k+2)!: series in long double for small a, the
  // closed form in long double above (the switch of drag_psi is at a = 1/2: both sides checked).
  EXPECT_EQ(drag_psi(0.0), 0.5);
  for (Real a :
       {1e-300, 1e-16, 1e-9, 1e-4, 1e-2, 0.1, 0.3, 0.4999, 0.5, 0.5001, 1.0, 3.0, 30.0, 1e3, 1e8}) {
    long double ref;
    if (a < 1) {
      long double term = 0.5L;
      ref = 0;
      for (int k = 0; k < 60; ++k) {
        ref += term;
        term *= -static_cast<long double>(a) / (k + 3);
      }
    } else {
      const long double A = a;
      ref = (A - 1 + std::exp(-A)) / (A * A);
    }
    EXPECT_LE(std::fabs(drag_psi(a) - static_cast<Real>(ref)), 4 * kEps * static_cast<Real>(ref))
        << "a=" << a;
  }
}

TEST(DragKick, FreeFlightIsTheExactSolution) {
  // x(T) = x + v∞ T + (v − v∞)(1 − e^{−a})/a·(m/K) against the flight of drag_kick.hpp, over
  // a = K T/m from 1e-9 to 1e3, and K = 0 (constant force: v T + F T²/2m).
  for (int s = 0; s < 2000; ++s) {
    const Real m = 1e-12 * (1 + 9 * counter_uniform(4, 1, s));
    const Real T = 1e-6 * (1 + counter_uniform(4, 2, s));
    const Real a = s % 10 == 0 ? 0.0 : std::pow(10.0, -9 + 12 * counter_uniform(4, 3, s));
    const Real K = a * m / T;
    const Real v = 0.01 * (counter_uniform(4, 4, s) - 0.5),
               u = 0.01 * (counter_uniform(4, 5, s) - 0.5);
    const Real F = 1e-9 * (counter_uniform(4, 6, s) - 0.5);
    const Real e = drag_drift_factor(K, T, 1 / m);
    const Real dx = v * T + e * (K != 0 ? F + K * (u - v) : F);
    // Reference in long double: for a ≥ 1 the relaxation form (well conditioned there), for
    // a < 1 the Taylor series of the flight in T (the v∞ form cancels as F/K grows).
    long double ref;
    const long double A = a, LT = T, Lm = m;
    if (a >= 1) {
      const long double vinf = static_cast<long double>(u) + static_cast<long double>(F) / K;
      ref = vinf * LT + (v - vinf) * (-std::expm1(-A)) * Lm / K;
    } else {
      // x(T) − x = v T + (F + K(u − v))/m · T² Σ_k (−a)^k/(k+2)!
      long double term = 0.5L, sum = 0;
      for (int k = 0; k < 60; ++k) {
        sum += term;
        term *= -A / (k + 3);
      }
      const long double acc =
          (static_cast<long double>(F) + static_cast<long double>(K) * (u - v)) / Lm;
      ref = static_cast<long double>(v) * LT + acc * LT * LT * sum;
    }
    const Real scale = (std::fabs(v) + std::fabs(u) + std::fabs(F) * T / m) * T;
    EXPECT_LE(std::fabs(dx - static_cast<Real>(ref)), 32 * kEps * scale) << "a=" << a;
  }
}

TEST(DragKick, ZeroDragIsThePlainKickBitwise) {
  for (int s = 0; s < 200; ++s) {
    const Real hm = 1e3 * counter_uniform(4, 1, s), v = counter_uniform(4, 2, s) - 0.5;
    const Real F = 1e-9 * (counter_uniform(4, 3, s) - 0.5);
    const Real c = drag_kick_factor(0.0, hm);
    EXPECT_EQ(c, hm);
    const Real plain = v + hm * F;
    const Real a = drag_kick(v, F, 0.0, 0.3, c);
    const Real b = drag_kick(v, F, 0.0, std::numeric_limits<Real>::quiet_NaN(), c);
    EXPECT_EQ(std::memcmp(&a, &plain, sizeof(Real)), 0);
    EXPECT_EQ(std::memcmp(&b, &plain, sizeof(Real)), 0);
  }
}

// ---------------------------------------------------------------------------------------------
// One particle, uniform flow, gravity and an added force: the exact solution.

namespace {

struct Single {
  std::unique_ptr<DemSolver> s;
  std::shared_ptr<TestDrag> hook;
  Exact ex;
  Real m;
};

Single make_single(Real dt, int dim = 3) {
  Single o;
  o.s = std::make_unique<DemSolver>(free_config(dim, dt, kG));
  o.hook = std::make_shared<TestDrag>();
  o.hook->tau = kTau;
  o.hook->u = kU;
  o.hook->f_add = V3{1e-9, 2e-9, -3e-9};
  o.s->set_external_force(o.hook);
  o.s->particles().add(7, 1e-4, -2e-4, 0.0, kV0.x, kV0.y, dim == 3 ? kV0.z : 0.0, kR, kRho);
  o.s->initialize();
  o.m = o.s->particles().m[0];
  const Real K = o.m / kTau;
  const V3 F{o.m * kG.x + o.hook->f_add.x, o.m * kG.y + o.hook->f_add.y,
             o.m * kG.z + o.hook->f_add.z};
  o.ex.v0 = V3{kV0.x, kV0.y, dim == 3 ? kV0.z : 0.0};
  o.ex.vinf = V3{kU.x + F.x / K, kU.y + F.y / K, kU.z + F.z / K};
  o.ex.tau = kTau;
  return o;
}

}  // namespace

TEST(DemDrag, SingleParticleStepTenthOfRelaxationTime) {
  // dt = 0.1 τp. With F, K, u constant each exact half kick is the exact velocity flow, so v is
  // exact (to rounding) at every step; the drift is the midpoint rule of ∫v dt (Strang splitting,
  // 2nd order): x_exact − x = Σ dt³/24 v''(ξ) = (dt²/24) (v'(t) − v'(0)) (1 + O((dt/τp)²)),
  // i.e. |x − x_exact| ≤ (dt²/24)|v0 − v∞|/τp, here 4.2e-4 τp |v0 − v∞| (2e-6 of the travel).
  for (const Real ratio : {0.1, 0.05}) {
    const Real dt = ratio * kTau;
    Single o = make_single(dt);
    const ParticleStore& p = o.s->particles();
    const V3 x0{p.x[0], p.y[0], p.z[0]};
    const int N = static_cast<int>(std::lround(20 / ratio));
    Real rel_x = 0, rel_v = 0;
    for (int n = 0; n < N; ++n) o.s->step();
    const Real t = N * dt;
    const Real v[3] = {p.vx[0], p.vy[0], p.vz[0]},
               x[3] = {p.x[0] - x0.x, p.y[0] - x0.y, p.z[0] - x0.z};
    for (int c = 0; c < 3; ++c) {
      const Real ve = o.ex.v(c, t);
      EXPECT_LE(std::fabs(v[c] - ve), 1e-12 * std::fabs(ve)) << "c=" << c;
      // Predicted leading error and the bound.
      const Real pred = dt * dt / 24 * o.ex.a0(c) * std::expm1(-t / kTau);
      const Real err = o.ex.x(c, t) - x[c];
      const Real bound = dt * dt / 24 * std::fabs(comp(o.ex.v0, c) - comp(o.ex.vinf, c)) / kTau;
      EXPECT_LE(std::fabs(err), bound) << "c=" << c;
      EXPECT_NEAR(err, pred, 0.01 * std::fabs(pred) + 1e-13 * std::fabs(x[c])) << "c=" << c;
      // Relative to the path scale |v∞| t + |v0 − v∞| τp: at most (dt/τp)²/24.
      const Real scale = std::fabs(comp(o.ex.vinf, c)) * t +
                         std::fabs(comp(o.ex.v0, c) - comp(o.ex.vinf, c)) * kTau;
      EXPECT_LE(std::fabs(err) / scale, ratio * ratio / 24) << "c=" << c;
      rel_x = std::max(rel_x, std::fabs(err) / scale);
      rel_v = std::max(rel_v, std::fabs(v[c] - ve) / std::fabs(ve));
    }
    std::printf(
        "dt/tau_p=%.2f steps=%d: max rel. velocity error %.2e, position error %.2e of the "
        "path (bound (dt/tau_p)^2/24 = %.2e)\n",
        ratio, N, rel_v, rel_x, ratio * ratio / 24);
  }
}

TEST(DemDrag, SingleParticleStepTenRelaxationTimes) {
  // dt = 10 τp (a = 5 per half kick): stable, monotone (no overshoot), exact terminal velocity.
  const Real dt = 10 * kTau;
  Single o = make_single(dt);
  const ParticleStore& p = o.s->particles();
  const V3 x0{p.x[0], p.y[0], p.z[0]};
  Real prev[3];
  for (int c = 0; c < 3; ++c) prev[c] = std::fabs(comp(o.ex.v0, c) - comp(o.ex.vinf, c));
  Real off_end = 0;
  for (int n = 1; n <= 40; ++n) {
    o.s->step();
    const Real t = n * dt;
    const Real v[3] = {p.vx[0], p.vy[0], p.vz[0]};
    for (int c = 0; c < 3; ++c) {
      const Real vinf = comp(o.ex.vinf, c), d0 = comp(o.ex.v0, c) - vinf, d = v[c] - vinf;
      const Real tol = 1e-13 * std::fabs(vinf);
      EXPECT_LE(std::fabs(v[c] - o.ex.v(c, t)), tol) << "n=" << n << " c=" << c;
      EXPECT_GE(d * d0, -tol * std::fabs(d0)) << "overshoot n=" << n << " c=" << c;  // same side
      EXPECT_LE(std::fabs(d), prev[c] + tol) << "n=" << n << " c=" << c;             // decays
      prev[c] = std::fabs(d);
      // Midpoint drift: the first step's error is below |v0 − v∞| τp, later steps add nothing
      // (v ≡ v∞ to rounding).
      const Real xe = o.ex.x(c, t), xn = (c == 0   ? p.x[0] - x0.x
                                          : c == 1 ? p.y[0] - x0.y
                                                   : p.z[0] - x0.z);
      EXPECT_LE(std::fabs(xn - xe), std::fabs(d0) * kTau + 1e-12 * std::fabs(xe)) << "n=" << n;
      if (n == 40) off_end = std::max(off_end, std::fabs(d) / std::fabs(vinf));
    }
  }
  EXPECT_LE(off_end, 1e-12);
}

TEST(DemDrag, ImpulseAccumulatorsMatchMomentumBalance) {
  // Window of 60 steps after 25: J = m (v_end − v_start) − (m g + F_add) T to 1e-12;
  // kdt = K T. A frozen particle feels the fluid: J = K u T; a driven one J = K (u − v_d) T.
  const Real dt = 0.1 * kTau;
  Single o = make_single(dt);
  ParticleStore& p = o.s->particles();
  const V3 vd{1e-3, 2e-3, -1e-3};
  // Frozen and driven particles far from the first one (no contacts anyway). They were added
  // after initialize(): insertion; they start at zero and get drag from the next evaluation on.
  p.add(8, 5e-3, 5e-3, 5e-3, 0, 0, 0, kR, kRho, kFrozen);
  p.add(9, -5e-3, -5e-3, -5e-3, vd.x, vd.y, vd.z, kR, kRho, kDriven);
  o.s->request_rebuild();
  ASSERT_EQ(p.jx.size(), 3u);
  EXPECT_EQ(p.jx[1], 0.0);
  for (int n = 0; n < 25; ++n) o.s->step();
  o.s->clear_drag_accumulators();
  const std::size_t i0 = slot_of(p, 7);
  const Real t0 = o.s->time();
  const V3 v_start{p.vx[i0], p.vy[i0], p.vz[i0]};
  const int N = 60;
  for (int n = 0; n < N; ++n) o.s->step();
  const Real T = N * dt;
  const std::size_t i = slot_of(p, 7), f = slot_of(p, 8), d = slot_of(p, 9);
  const Real m = p.m[i], K = m / kTau;
  // J is the impulse received from the hook: drag plus its add() force F_add.
  const Real Fo[3] = {m * kG.x, m * kG.y, m * kG.z};
  const Real Fa[3] = {o.hook->f_add.x, o.hook->f_add.y, o.hook->f_add.z};
  const Real J[3] = {p.jx[i], p.jy[i], p.jz[i]};
  const Real v_end[3] = {p.vx[i], p.vy[i], p.vz[i]};
  for (int c = 0; c < 3; ++c) {
    const Real Jref = m * (v_end[c] - comp(v_start, c)) - Fo[c] * T;
    EXPECT_LE(std::fabs(J[c] - Jref), 1e-12 * std::fabs(Jref)) << "c=" << c;
    // The exact ODE's impulse K ∫(u − v) dt over the window.
    const Real Jex = K * (comp(kU, c) * T - (o.ex.x(c, t0 + T) - o.ex.x(c, t0))) + Fa[c] * T;
    EXPECT_LE(std::fabs(J[c] - Jex), 1e-9 * std::fabs(Jex)) << "c=" << c;
  }
  EXPECT_LE(std::fabs(p.kdt[i] - K * T), 1e-12 * K * T);
  // Frozen: v = 0, not kicked, J = K u T + F_add T.
  EXPECT_EQ(p.vx[f], 0.0);
  EXPECT_EQ(p.vy[f], 0.0);
  const Real Kf = p.m[f] / kTau;
  for (int c = 0; c < 3; ++c) {
    const Real Jf = c == 0 ? p.jx[f] : c == 1 ? p.jy[f] : p.jz[f];
    const Real Jfref = Kf * comp(kU, c) * T + Fa[c] * T;
    EXPECT_LE(std::fabs(Jf - Jfref), 1e-12 * std::fabs(Jfref));
    const Real Jd = c == 0 ? p.jx[d] : c == 1 ? p.jy[d] : p.jz[d];
    const Real Jdref = Kf * (comp(kU, c) - comp(vd, c)) * T + Fa[c] * T;
    EXPECT_LE(std::fabs(Jd - Jdref), 1e-12 * std::fabs(Jdref));
  }
  EXPECT_LE(std::fabs(p.kdt[f] - Kf * T), 1e-12 * Kf * T);
  EXPECT_EQ(p.vx[d], vd.x);  // driven: velocity untouched
  EXPECT_EQ(p.vz[d], vd.z);
}

TEST(DemDrag, InsertedParticleStartsAtZero) {
  // A particle added mid-run has no drag in the first half kick after it (no evaluation has
  // seen it yet) and its accumulators start at zero: kdt = K (N dt − dt/2).
  const Real dt = 0.1 * kTau;
  Single o = make_single(dt);
  for (int n = 0; n < 10; ++n) o.s->step();
  o.s->clear_drag_accumulators();
  ParticleStore& p = o.s->particles();
  p.add(20, 4e-3, 0, 0, 0, 0, 0, kR, kRho);
  o.s->request_rebuild();
  for (int n = 0; n < 10; ++n) o.s->step();
  const std::size_t i = slot_of(p, 20), j = slot_of(p, 7);
  const Real K = p.m[i] / kTau;
  EXPECT_LE(std::fabs(p.kdt[i] - K * (9.5 * dt)), 1e-12 * K * dt);
  EXPECT_LE(std::fabs(p.kdt[j] - K * (10 * dt)), 1e-12 * K * dt);
}

TEST(DemDrag, TwoDimensionalKeepsVzZero) {
  // 2D: a fluid velocity with u_z ≠ 0 must not create v_z, nor a z impulse.
  DemConfig c = free_config(2, 0.1 * kTau, V3{0.3, -9.81, 0});
  DemSolver s(c);
  auto hook = std::make_shared<TestDrag>();
  hook->tau = kTau;
  hook->u = V3{1e-3, 2e-3, 0.5};
  s.set_external_force(hook);
  s.particles().add(1, 0, 0, 0, 1e-3, 0, 0, kR, kRho);
  s.particles().add(2, 5e-3, 5e-3, 0, 0, 0, 0, kR, kRho, kFrozen);
  s.initialize();
  for (int n = 0; n < 50; ++n) s.step();
  const ParticleStore& p = s.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.vz[i], 0.0);
    EXPECT_EQ(p.z[i], 0.0);
    EXPECT_EQ(p.jz[i], 0.0);
    EXPECT_NE(p.jx[i], 0.0);
  }
}

// ---------------------------------------------------------------------------------------------
// Many particles: the K = 0 path and thread determinism.

namespace {

/// Hertz + damping + friction, gravity, walls or periodic, a jittered lattice with small overlaps
/// and random velocities; a few frozen and driven particles.
std::unique_ptr<DemSolver> make_many(int per_axis, bool walls,
                                     std::shared_ptr<ExternalForce> hook) {
  const Real r = 1e-5, a = 2.05 * r, L = per_axis * a;
  DemConfig c;
  c.dimension = 3;
  c.lo = {0, 0, 0};
  c.hi = {L, L, L};
  c.periodic = {!walls, !walls, !walls};
  if (walls)
    for (int ax = 0; ax < 3; ++ax) {
      Wall lo, hi;
      lo.axis = hi.axis = ax;
      lo.position = 0, lo.inward = 1;
      hi.position = L, hi.inward = -1;
      c.walls.push_back(lo), c.walls.push_back(hi);
    }
  c.choice = ContactChoice{false, true, true, false, false, false};
  contact::ContactMaterial mat;
  mat.E = 1e7;
  mat.G = 4e6;
  mat.alpha = contact::tsuji_alpha(0.5);
  mat.mu = 0.3;
  c.pair = c.wall = mat;
  c.dt = 1e-8;
  c.skin = 0.1 * r;
  c.max_radius = r;
  c.gravity = V3{0, 0, -9.81};
  auto s = std::make_unique<DemSolver>(c);
  if (hook) s->set_external_force(hook);
  std::int64_t id = 0;
  for (int k = 0; k < per_axis; ++k)
    for (int j = 0; j < per_axis; ++j)
      for (int i = 0; i < per_axis; ++i, ++id) {
        const auto q = static_cast<std::uint64_t>(id);
        const Real jit = 0.05 * r;
        const std::uint8_t fl = id % 97 == 5 ? kFrozen : id % 89 == 3 ? kDriven : 0;
        const Real sv = fl & kFrozen ? 0.0 : 0.05;
        s->particles().add(id, (i + 0.5) * a + jit * (2 * counter_uniform(5, 1, q) - 1),
                           (j + 0.5) * a + jit * (2 * counter_uniform(5, 2, q) - 1),
                           (k + 0.5) * a + jit * (2 * counter_uniform(5, 3, q) - 1),
                           sv * counter_normal(5, 4, q), sv * counter_normal(5, 5, q),
                           sv * counter_normal(5, 6, q), r * (1 + 0.02 * counter_uniform(5, 7, q)),
                           2500, fl);
      }
  s->initialize();
  return s;
}

std::vector<Real> state_by_id(const DemSolver& s, bool acc) {
  const ParticleStore& p = s.particles();
  const int w = acc ? 13 : 9;
  std::vector<Real> out(p.size() * static_cast<std::size_t>(w));
  for (std::size_t i = 0; i < p.size(); ++i) {
    Real* o = &out[static_cast<std::size_t>(p.id[i]) * static_cast<std::size_t>(w)];
    const Real v[13] = {p.x[i],
                        p.y[i],
                        p.z[i],
                        p.vx[i],
                        p.vy[i],
                        p.vz[i],
                        p.wx[i],
                        p.wy[i],
                        p.wz[i],
                        acc ? p.jx[i] : 0,
                        acc ? p.jy[i] : 0,
                        acc ? p.jz[i] : 0,
                        acc ? p.kdt[i] : 0};
    std::memcpy(o, v, static_cast<std::size_t>(w) * sizeof(Real));
  }
  return out;
}

long differing(const std::vector<Real>& a, const std::vector<Real>& b) {
  if (a.size() != b.size()) return -1;
  long d = 0;
  for (std::size_t k = 0; k < a.size(); ++k) d += std::memcmp(&a[k], &b[k], sizeof(Real)) != 0;
  return d;
}

}  // namespace

TEST(DemDrag, ZeroDragBitIdenticalToNoHook) {
  // (a) no hook vs a drag hook with K = 0 (u ≠ 0) that adds nothing; (b) a hook adding a force
  // without drag vs the same hook with K = 0 drag. Walls, contacts, gravity, frozen, driven.
  auto zero = std::make_shared<TestDrag>();
  zero->K = 0;
  zero->u = V3{0.3, -0.2, 0.1};
  auto force_only = std::make_shared<TestDrag>();
  force_only->drag_ = false;
  force_only->f_add = V3{1e-9, -2e-9, 5e-10};
  auto force_zero = std::make_shared<TestDrag>(*force_only);
  force_zero->drag_ = true;
  force_zero->u = V3{0.3, -0.2, 0.1};
  auto a = make_many(8, true, nullptr), b = make_many(8, true, zero);
  auto c = make_many(8, true, force_only), d = make_many(8, true, force_zero);
  EXPECT_TRUE(b->particles().drag_accumulators);
  EXPECT_FALSE(a->particles().drag_accumulators);
  EXPECT_TRUE(a->particles().jx.empty());
  EXPECT_TRUE(c->particles().jx.empty());
  for (int n = 0; n < 400; ++n) a->step(), b->step(), c->step(), d->step();
  EXPECT_GT(a->rebuilds(), 1);
  EXPECT_GT(a->stats().contacts, 0);
  EXPECT_EQ(differing(state_by_id(*a, false), state_by_id(*b, false)), 0);
  EXPECT_EQ(differing(state_by_id(*c, false), state_by_id(*d, false)), 0);
  for (std::size_t i = 0; i < b->particles().size(); ++i) EXPECT_EQ(b->particles().jx[i], 0.0);
  // Memory estimate counts the accumulators only where they exist.
  EXPECT_EQ(b->particles().bytes_per_particle() - a->particles().bytes_per_particle(),
            4 * sizeof(Real));
}

/// The same uniform K, u and force for every slot (slot order does not matter), telling the
/// solver after its first call that nothing changed; counts its calls.
class StaticDrag : public TestDrag {
 public:
  bool say_unchanged = false;
  mutable int adds = 0, drags = 0;
  void add(const ParticleStore& p, Real t, ForceArrays f) override {
    ++adds;
    TestDrag::add(p, t, f);
  }
  void drag(const ParticleStore& p, Real t, DragArrays d) override {
    ++drags;
    TestDrag::drag(p, t, d);
  }
  bool add_unchanged(const ParticleStore&) const override { return say_unchanged && adds > 0; }
  bool drag_unchanged(const ParticleStore&) const override { return say_unchanged && drags > 0; }
};

TEST(DemDrag, UnchangedHookIsNotCalledAgainAndGivesTheSameBits) {
  // A hook whose values do not change (the coupling within a fluid step, Stokes drag) is
  // called once; the solver keeps its arrays, through rebuilds too when the values do not
  // depend on the slot: the trajectories are bitwise those of a hook called every step.
  auto run = [](bool unchanged, int& adds, int& drags) {
    auto hook = std::make_shared<StaticDrag>();
    hook->K = 3e-10;
    hook->u = V3{0.01, -0.005, 0.002};
    hook->f_add = V3{1e-10, 0, -2e-10};
    hook->say_unchanged = unchanged;
    auto s = make_many(8, false, hook);
    for (int n = 0; n < 200; ++n) s->step();
    EXPECT_GT(s->rebuilds(), 1);
    adds = hook->adds, drags = hook->drags;
    return state_by_id(*s, true);
  };
  int a0 = 0, d0 = 0, a1 = 0, d1 = 0;
  const auto every = run(false, a0, d0), once = run(true, a1, d1);
  EXPECT_EQ(differing(every, once), 0);
  EXPECT_EQ(a0, 201);  // initialize + 200 steps
  EXPECT_EQ(d0, 201);
  EXPECT_EQ(a1, 1);
  EXPECT_EQ(d1, 1);
}

TEST(DemDrag, OneVsTwoThreadsBitwise) {
  // 18³ = 5832 particles (> kParallelMin): every DEM loop runs in parallel with 2 threads.
  ASSERT_GT(18u * 18u * 18u, kParallelMin);
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    auto hook = std::make_shared<TestDrag>();
    hook->field = true;
    hook->tau = 1e-8;  // τp from 0.3 to 30 DEM steps
    hook->u = V3{0.01, 0, -0.01};
    hook->f_add = V3{1e-10, 0, 0};
    auto s = make_many(18, false, hook);
    for (int n = 0; n < 150; ++n) {
      if (n % 50 == 0) s->clear_drag_accumulators();
      s->step();
    }
    EXPECT_GT(s->rebuilds(), 1);
    return state_by_id(*s, true);
  };
  const int before = omp_get_max_threads();
  const auto one = run(1), two = run(2);
  omp_set_num_threads(before);
  EXPECT_EQ(differing(one, two), 0);
  ASSERT_EQ(one.size(), 5832u * 13u);
  // The accumulators are non-trivial.
  long nonzero = 0;
  for (std::size_t i = 0; i < 5832; ++i) nonzero += one[i * 13 + 9] != 0;
  EXPECT_GT(nonzero, 5000);
}

TEST(ParticleStoreDrag, AccumulatorsFollowPermuteAndAdd) {
  ParticleStore p;
  for (int i = 0; i < 5; ++i) p.add(i, i, 0, 0, 0, 0, 0, 1e-5, 1000);
  EXPECT_TRUE(p.jx.empty());
  const std::size_t b0 = p.bytes_per_particle();
  p.permute({4, 3, 2, 1, 0});  // without accumulators
  EXPECT_TRUE(p.kdt.empty());
  p.set_drag_accumulators(true);
  EXPECT_EQ(p.bytes_per_particle(), b0 + 4 * sizeof(Real));
  ASSERT_EQ(p.kdt.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) p.jx[i] = static_cast<Real>(p.id[i]), p.kdt[i] = -p.jx[i];
  p.add(5, 0, 0, 0, 0, 0, 0, 1e-5, 1000);
  EXPECT_EQ(p.jx.size(), 6u);
  EXPECT_EQ(p.jx[5], 0.0);
  p.jx[5] = 5;
  p.kdt[5] = -5;
  p.permute({5, 2, 0});  // drops three
  ASSERT_EQ(p.jx.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(p.jx[i], static_cast<Real>(p.id[i]));
    EXPECT_EQ(p.kdt[i], -static_cast<Real>(p.id[i]));
  }
  p.clear_drag_accumulators();
  EXPECT_EQ(p.jx[0], 0.0);
  p.set_drag_accumulators(false);
  EXPECT_TRUE(p.jx.empty());
  EXPECT_EQ(p.bytes_per_particle(), b0);
}
