// The particle injector (injector.hpp, kernels/inlet_sampling.hpp): the mean-flux rate of the
// paper's channel and pipe against physics.md §1.4, the flux-weighted draw against the analytic
// distribution of a parabolic profile, no overlap (particles, walls, the cylinder) in a crowded
// slab, delays instead of drops, reproducibility and the checkpoint round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "lbdem/dem/injector.hpp"
#include "lbdem/dem/kernels/inlet_sampling.hpp"
#include "lbdem/io/state.hpp"

namespace lbdem::dem {
namespace {

constexpr double kU = 2.9167e-3;  // m/s, mean velocity of the paper's Re = 0.75 case
constexpr double kD = 10e-6;      // m, particle diameter

scene::Geometry channel2d(double L, double H) {
  scene::Geometry g;
  g.dimension = 2;
  g.shape = scene::Shape::kChannel;
  g.lo = {0, 0, 0};
  g.hi = {L, H, 0};
  return g;
}

scene::Geometry pipe3d(double L, double R) {
  scene::Geometry g;
  g.dimension = 3;
  g.shape = scene::Shape::kPipe;
  g.lo = {0, 0, 0};
  g.hi = {L, 2 * R, 2 * R};
  g.radius = R;
  g.axis_yz = {R, R};
  return g;
}

InletFlow plane_poiseuille(double U, double H) {
  return [U, H](const double x[3], double u[3]) {
    u[0] = 6 * U * x[1] * (H - x[1]) / (H * H);
    u[1] = u[2] = 0;
  };
}

InletFlow hagen_poiseuille(double U, double R) {
  return [U, R](const double x[3], double u[3]) {
    const double dy = x[1] - R, dz = x[2] - R, r2 = dy * dy + dz * dz;
    u[0] = r2 < R * R ? 2 * U * (1 - r2 / (R * R)) : 0.0;
    u[1] = u[2] = 0;
  };
}

InjectSpec spec(double phi) {
  InjectSpec s;
  s.solid_fraction = phi;
  s.diameter = kD;
  s.seed = 12345;
  return s;
}

// --------------------------------------------------------------------------- rates

TEST(InjectorRate, PaperChannel2D) {
  // physics.md §1.4: 2D, f = φ U H / (π d²/4) = 928 s⁻¹ (H = 0.25 mm, φ = 0.1).
  const double H = 0.25e-3, phi = 0.1;
  Injector in(spec(phi), channel2d(2e-3, H));
  in.set_flow(plane_poiseuille(kU, H));
  const Injector::Rates r = in.compute_rates();
  EXPECT_NEAR(r.Q / (kU * H), 1.0, 1e-4);  // Q₂ = ∫u dy = U H
  const double f = phi * kU * H / (kPi * kD * kD / 4);
  EXPECT_NEAR(r.rate / f, 1.0, 1e-4);
  EXPECT_NEAR(r.rate, 928.0, 0.5);               // the table's rounded value
  EXPECT_NEAR(r.u_max / (1.5 * kU), 1.0, 1e-6);  // centreline 3U/2
  // φ V / V_p = 637 over the paper's 2 mm (physics.md §1.4)
  EXPECT_NEAR(in.expected_count(), 0.1 * H * 2e-3 / (kPi * kD * kD / 4), 1e-9);
  EXPECT_NEAR(in.expected_count(), 637.0, 0.5);
  // flux balance with centres ≥ r from the walls: N = f L (H − 2r)/Q_c, Q_c = U H (1 − 2(3s² −
  // 2s³)), s = r/H (the flux of the two strips the centres cannot reach)
  const double s = 0.5 * kD / H, Qc = kU * H * (1 - 2 * (3 * s * s - 2 * s * s * s));
  EXPECT_NEAR(r.steady_count / (r.rate * 2e-3 * (H - kD) / Qc), 1.0, 1e-6);
}

TEST(InjectorRate, PaperPipe3D) {
  // physics.md §1.4: 3D pipe, f = 6 φ U R² / d³ = 13 672 s⁻¹ (R = 0.125 mm, the paper's
  // φ_3D = 0.05).
  const double R = 0.125e-3, phi = 0.05;
  Injector in(spec(phi), pipe3d(2e-3, R));
  in.set_flow(hagen_poiseuille(kU, R));
  const Injector::Rates r = in.compute_rates();
  EXPECT_NEAR(r.Q / (kPi * R * R * kU), 1.0, 1e-4);
  EXPECT_NEAR(r.rate / (6 * phi * kU * R * R / (kD * kD * kD)), 1.0, 1e-4);
  EXPECT_NEAR(r.rate, 13672.0, 1.0);
  EXPECT_NEAR(in.expected_count(), 9375.0, 0.5);
}

TEST(InjectorRate, PolydisperseUsesTheMeanVolume) {
  // Diameters uniform in [d(1-p), d(1+p)]: E[D³] = d³(1 + p²), E[D²] = d²(1 + p²/3); check the
  // closed forms against a midpoint average over the distribution.
  const double p = 0.4;
  for (int dim : {2, 3}) {
    const int m = 100000;
    double mean = 0;
    for (int k = 0; k < m; ++k)
      mean += inlet::particle_measure(dim, 0.5 * kD * (1 + p * (2 * (k + 0.5) / m - 1))) / m;
    EXPECT_NEAR(inlet::mean_particle_measure(dim, kD, p) / mean, 1.0, 1e-9) << dim;
  }
}

// --------------------------------------------------------------------------- sampling

// Mean of u(y) over sampled y against ∫u²/∫u (flux) or ∫u/(b − a) (uniform) over the centres'
// band [r, H − r]; the standard error from the second moment of the same distribution, 4σ.
TEST(InjectorSampling, FluxWeightedMatchesTheParabola) {
  const double H = 0.25e-3, r = 0.5 * kD, a = r, b = H - r;
  inlet::Section s;
  s.dim = 2;
  s.lo[1] = 0, s.hi[1] = H;
  auto u = [&](double, double y, double) { return 6 * kU * y * (H - y) / (H * H); };
  // moments ∫_a^b u^k dy by the midpoint rule on 10^5 cells (exact to ~1e-10 relative)
  auto moment = [&](int k) {
    const int m = 100000;
    double q = 0;
    for (int j = 0; j < m; ++j) q += std::pow(u(0, a + (j + 0.5) * (b - a) / m, 0), k);
    return q * (b - a) / m;
  };
  const double m0 = b - a, m1 = moment(1), m2 = moment(2), m3 = moment(3);
  const double u_bound = 1.05 * 1.5 * kU;
  const int n = 20000;
  for (bool flux : {true, false}) {
    double sum = 0;
    for (int i = 0; i < n; ++i) {
      double x[3];
      ASSERT_TRUE(inlet::draw_centre(s, 7, i, 0, 0.0, kD, r, flux, u_bound, u, x));
      ASSERT_GE(x[1], a);
      ASSERT_LE(x[1], b);
      ASSERT_GE(x[0], r);
      ASSERT_LE(x[0], r + kD);
      sum += u(0, x[1], 0);
    }
    const double mean = sum / n;
    const double e1 = flux ? m2 / m1 : m1 / m0, e2 = flux ? m3 / m1 : m2 / m0;
    const double sigma = std::sqrt((e2 - e1 * e1) / n);
    EXPECT_NEAR(mean, e1, 4 * sigma) << (flux ? "flux" : "uniform");
    // the two rules are told apart: 1.2 U against 1.0 U (flux over the full height: 6/5 U)
    const double other = flux ? m1 / m0 : m2 / m1;
    EXPECT_GT(std::abs(mean - other), 20 * sigma);
  }
}

TEST(InjectorSampling, PipeCentresStayInsideTheCylinder) {
  const double R = 0.125e-3, r = 0.5 * kD;
  inlet::Section s;
  s.dim = 3;
  s.pipe = true;
  s.yc = s.zc = s.R = R;
  s.hi[1] = s.hi[2] = 2 * R;
  auto u = [&](double, double y, double z) {
    const double r2 = (y - R) * (y - R) + (z - R) * (z - R);
    return r2 < R * R ? 2 * kU * (1 - r2 / (R * R)) : 0.0;
  };
  // flux-weighted over the disk of centres ρ ≤ R − r: E[u] = ∫u² dA/∫u dA
  // = 2U·(2/3)(1 − c³)/(1 − c²)... with c = 1 − s², s = (R − r)/R: checked by quadrature.
  const double c = R - r;
  auto moment = [&](int k) {
    const int m = 100000;
    double q = 0;
    for (int j = 0; j < m; ++j) {
      const double rho = (j + 0.5) * c / m;
      q += std::pow(2 * kU * (1 - rho * rho / (R * R)), k) * rho;
    }
    return q * c / m;
  };
  const double e1 = moment(2) / moment(1), e2 = moment(3) / moment(1);
  const int n = 20000;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    double x[3];
    ASSERT_TRUE(inlet::draw_centre(s, 9, i, 0, 0.0, kD, r, true, 1.05 * 2 * kU, u, x));
    const double rho = std::hypot(x[1] - R, x[2] - R);
    ASSERT_LE(rho + r, R);
    sum += u(0, x[1], x[2]);
  }
  EXPECT_NEAR(sum / n, e1, 4 * std::sqrt((e2 - e1 * e1) / n));
}

// --------------------------------------------------------------------------- insertion

void expect_no_overlap(const ParticleStore& p, int dim) {
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
      const double s2 = dx * dx + dy * dy + (dim == 3 ? dz * dz : 0.0);
      const double rr = p.r[i] + p.r[j];
      ASSERT_GE(s2, rr * rr * (1 - 1e-12)) << "ids " << p.id[i] << " and " << p.id[j];
    }
}

TEST(InjectorInsertion, CrowdedChannelSlabNeverOverlapsAndDelays) {
  const double H = 0.1e-3, L = 1e-3;  // 10 diameters across
  InjectSpec sp = spec(0.1);
  sp.rate = 1e7;  // far more than the slab holds: the inlet jams
  sp.polydispersity = 0.3;
  sp.max_attempts = 50;
  Injector in(sp, channel2d(L, H));
  in.set_flow(plane_poiseuille(kU, H));
  ParticleStore p;
  // existing particles in and near the slab (ids 0..), one of them touching the wall
  for (int k = 0; k < 5; ++k) p.add(k, 8e-6 + 4e-6 * k, 5e-6 + 20e-6 * k, 0, 0, 0, 0, 5e-6, 2600);
  const std::size_t n0 = p.size();
  // 40 calls with everything drifting 1 µm downstream in between (many insertions against the
  // earlier ones), then 20 with nothing moving (the slab jams)
  double t = 0;
  for (int call = 0; call < 60; ++call, t += 1e-6) {
    in.inject(p, t);
    if (call < 40)
      for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += 1e-6;
  }
  const double t_end = t - 1e-6;
  // Measured: 32 inserted (the draws are counter-based, keyed by the seed: the same count on
  // every machine). The first version asked for > 40, which never held; it was lowered to > 25
  // without a reason. ≥ 30 keeps 2 for a draw accepted or rejected by rounding at a tangency;
  // fewer means the injector inserts less into the same gaps (e.g. gives up after fewer tries).
  ASSERT_GE(p.size(), n0 + 30);
  expect_no_overlap(p, 2);
  for (std::size_t i = n0; i < p.size(); ++i) {
    EXPECT_GE(p.y[i] - p.r[i], 0.0);
    EXPECT_LE(p.y[i] + p.r[i], H);
    EXPECT_GE(p.x[i] - p.r[i], 0.0);
    EXPECT_GE(p.r[i], 0.5 * kD * 0.7);
    EXPECT_LE(p.r[i], 0.5 * kD * 1.3);
    EXPECT_EQ(p.id[i], static_cast<std::int64_t>(i));  // fresh ids after the largest
    double u[3];
    plane_poiseuille(kU, H)(std::array<double, 3>{p.x[i], p.y[i], 0}.data(), u);
    EXPECT_EQ(p.vx[i], u[0]);  // the local fluid velocity (y does not drift)
  }
  // jammed: every call once the slab had filled was a delay, nothing was dropped
  EXPECT_GT(in.delays(), 40);
  EXPECT_EQ(in.injected(), static_cast<long long>(p.size() - n0));
  EXPECT_NEAR(double(in.injected()) + in.due(), sp.rate * t_end, 1e-9 * sp.rate * t_end);
  // the new circles (radius ≥ 0.35 d) lie in x ∈ [0, slab + 1.3 d + 40 µm of drift]
  EXPECT_LT(double(p.size() - n0) * kPi * std::pow(0.35 * kD, 2),
            (in.spec().slab + 1.3 * kD + 40e-6) * H);
}

TEST(InjectorInsertion, CrowdedPipeSlabStaysInsideTheCylinder) {
  const double R = 0.05e-3, L = 1e-3;
  InjectSpec sp = spec(0.1);
  sp.rate = 1e8;
  sp.polydispersity = 0.2;
  Injector in(sp, pipe3d(L, R));
  in.set_flow(hagen_poiseuille(kU, R));
  ParticleStore p;
  double t = 0;
  for (int call = 0; call < 30; ++call, t += 1e-6) in.inject(p, t);
  ASSERT_GT(p.size(), 30u);
  expect_no_overlap(p, 3);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_LE(std::hypot(p.y[i] - R, p.z[i] - R) + p.r[i], R * (1 + 1e-12));
    EXPECT_GE(p.x[i] - p.r[i], 0.0);
    EXPECT_GT(p.vx[i], 0.0);
  }
  EXPECT_GT(in.delays(), 0);
}

TEST(InjectorInsertion, DueCountsFromStartAndNothingIsLostInARoomyInlet) {
  const double H = 0.25e-3;
  InjectSpec sp = spec(0.1);
  sp.rate = 5e4;  // 5 per call: the empty slab always has room
  sp.start = 1e-3;
  Injector in(sp, channel2d(2e-3, H));
  in.set_flow(plane_poiseuille(kU, H));
  ParticleStore p;
  p.add(41, 1e-3, 1e-4, 0, 0, 0, 0, 5e-6, 2600);  // downstream: ids continue after 41
  for (int call = 0; call <= 20; ++call) {
    const double t = call * 1e-4;
    in.inject(p, t);
    if (t < sp.start - 1e-12) {
      EXPECT_EQ(p.size(), 1u);
    }
    // move every injected particle far downstream: the slab is empty at every call
    for (std::size_t i = 1; i < p.size(); ++i) p.x[i] = 1.5e-3 + 1e-6 * double(i);
  }
  const double due_total = sp.rate * (20 * 1e-4 - sp.start);  // from start to the last call
  EXPECT_EQ(in.delays(), 0);
  EXPECT_NEAR(double(in.injected()) + in.due(), due_total, 1e-9 * due_total);
  EXPECT_LT(in.due(), 1.0);
  EXPECT_EQ(p.id[1], 42);
}

std::vector<double> snapshot(const ParticleStore& p) {
  std::vector<double> v;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (double q : {p.x[i], p.y[i], p.z[i], p.vx[i], p.r[i], double(p.id[i])}) v.push_back(q);
  return v;
}

TEST(InjectorInsertion, SameSeedSamePositionsBitwise) {
  const double H = 0.1e-3;
  auto run = [&](std::uint64_t seed) {
    InjectSpec sp = spec(0.1);
    sp.rate = 3e6;
    sp.polydispersity = 0.2;
    sp.seed = seed;
    Injector in(sp, channel2d(1e-3, H));
    in.set_flow(plane_poiseuille(kU, H));
    ParticleStore p;
    for (int call = 0; call < 20; ++call) {
      in.inject(p, call * 1e-6);
      for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += 2e-6;  // drift downstream
    }
    return snapshot(p);
  };
  const auto a = run(5), b = run(5), c = run(6);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  EXPECT_NE(a, c);
}

TEST(InjectorInsertion, CheckpointContinuesBitForBit) {
  const double H = 0.1e-3;
  InjectSpec sp = spec(0.1);
  sp.rate = 3e6;
  auto make = [&] {
    auto in = std::make_unique<Injector>(sp, channel2d(1e-3, H));
    in->set_flow(plane_poiseuille(kU, H));
    return in;
  };
  auto advance = [](Injector& in, ParticleStore& p, int from, int to) {
    for (int call = from; call < to; ++call) {
      in.inject(p, call * 1e-6);
      for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += 2e-6;
    }
  };
  ParticleStore whole, half;
  auto a = make(), b = make();
  advance(*a, whole, 0, 30);
  advance(*b, half, 0, 13);
  io::State st;
  b->save(st, "particles/inject/");
  EXPECT_TRUE(st.has("particles/inject/serial"));
  EXPECT_TRUE(st.has("particles/inject/due"));
  auto c = make();
  c->load(st, "particles/inject/");
  advance(*c, half, 13, 30);
  EXPECT_EQ(snapshot(whole), snapshot(half));
  EXPECT_EQ(a->delays(), c->delays());
  EXPECT_EQ(a->injected(), c->injected());
  EXPECT_EQ(a->due(), c->due());
  // a missing entry is an error naming it
  io::State empty;
  EXPECT_THROW(c->load(empty, "particles/inject/"), io::StateError);
}

}  // namespace
}  // namespace lbdem::dem
