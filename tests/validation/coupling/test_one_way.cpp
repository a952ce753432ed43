// One-way coupling validation (physics.md §5.1–5.5, §6): particles feel the fluid, the fluid does
// not feel them. Each case has a closed-form reference:
//   - Stokes settling in a fluid at rest: the exact ODE m dv/dt = (m − ρ_f V_p) g − 3πμd v, with
//     Δt_DEM ≪ τ_p and with Δt_DEM = Δt_LBM = 5 τ_p (the exponential drag integrator);
//   - tracers in plane Poiseuille flow: v → u(y), residual = the kernel's interpolation error;
//   - the steady LBM field and the analytic profile give the same trajectories up to the
//     fluid's own error (plus that interpolation error, which the analytic field does not have);
//   - two-way ε: a frozen particle touching a flat or curved wall keeps its whole volume.
// The grids are a few thousand nodes: one OpenMP thread is the fastest there and does not
// depend on the load of a shared machine (test_coupling_conservation.cpp checks 1 vs 2 threads).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>

#include "coupled_case.hpp"

namespace lbdem::coupling::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Particle and fluid of every case (the paper's values, physics.md §1.4).
constexpr double kD = 10e-6, kRhoP = 2600, kRhoF = 1000, kMu = 1e-3, kG = 9.81;
constexpr double kVp = kPi * kD * kD * kD / 6, kMass = kRhoP * kVp;
constexpr double kTauP = kMass / (3 * kPi * kMu * kD);  // = ρ_p d²/(18μ) = 14.4 µs

/// 3D periodic box of n³ nodes (dx = 10 µm), fluid at rest, one sphere at the centre (shifted by
/// a fraction of a cell), gravity along −z, buoyancy on; `extra` adds deck lines.
std::string settling_deck(double tau, int n, const std::string& extra) {
  const double dx = 10e-6, L = n * dx, c = 0.5 * L + 0.3 * dx;
  return periodic_box(n, n, dx,
                      fmt::format(R"(
[fluid]
density = {rf:.17g}
viscosity = {mu:.17g}
tau = {tau:.17g}
[particles]
diameter = {d:.17g}
density = {rp:.17g}
gravity = [0.0, 0.0, {g:.17g}]
[particles.init]
mode = "list"
positions = [{c:.17g}, {c:.17g}, {c:.17g}]
[coupling]
mode = "one_way"
fluid_field = "steady"
drag = "stokes"
buoyancy = true
{extra}
)",
                                  fmt::arg("rf", kRhoF), fmt::arg("mu", kMu), fmt::arg("tau", tau),
                                  fmt::arg("d", kD), fmt::arg("rp", kRhoP), fmt::arg("g", -kG),
                                  fmt::arg("c", c), fmt::arg("extra", extra)));
}

/// Exact solution of m dv/dt = (m − ρ_f V_p) g − K v, v(0) = 0, K = 3πμd (Stokes, no ε in one-way):
/// v(t) = U_t (1 − e^{−t/τ}), U_t = (m − ρ_f V_p) g / K = (ρ_p − ρ_f) g d²/(18μ), τ = m/K.
/// Along z (gravity −z): v_z = −v(t).
double settling_velocity(double t) {
  const double Ut = (kRhoP - kRhoF) * kG * kD * kD / (18 * kMu);
  return -Ut * -std::expm1(-t / kTauP);
}
double terminal_velocity() {
  return -(kRhoP - kRhoF) * kG * kD * kD / (18 * kMu);
}

TEST(CouplingOneWay, StokesSettlingFollowsExactOde) {
  // Fluid at rest in a periodic box: the steady field is u = 0 exactly (nothing drives it), so
  // the particle sees constant F = (m − ρ_f V_p) g and K = 3πμd: the exponential half kicks are
  // exact, and the only error is rounding (~1e-16 per step × ~3500 DEM steps). Tolerance 1e-6
  // relative: far above rounding, far below what a drag not integrated exactly gives at this
  // step (an explicit drag update errs by O(Δt_DEM/τ_p) = 4e-3 relative).
  // No Hasimoto correction: one-way, the fluid does not feel the particle.
  Threads one(1);
  auto c = Coupled::from_text(settling_deck(0.8, 16, ""));
  c.initialize();
  const double dt_dem = c.particles().solver().dt();
  double worst = 0, worst_xy = 0;
  long done = 0;
  for (long at : {1, 2, 3, 5, 8, 13, 20}) {  // fluid steps (dt = 10 µs = 0.69 τ_p)
    c.run(at - done);
    done = at;
    const double t = c.particles().solver().time();
    const double ve = settling_velocity(t);
    const double err = std::abs(c.store().vz[0] - ve) / std::abs(ve);
    worst = std::max(worst, err);
    worst_xy = std::max({worst_xy, std::abs(c.store().vx[0]), std::abs(c.store().vy[0])});
    EXPECT_LE(err, 1e-6) << "t/τp = " << t / kTauP << ": v = " << c.store().vz[0] << " m/s, exact "
                         << ve;
  }
  // Nothing acts across gravity: v_x = v_y = 0 (to rounding of a zero fluid velocity).
  EXPECT_LE(worst_xy, 1e-12 * std::abs(terminal_velocity()));
  const double t_end = c.particles().solver().time();
  print_validation("coupling_stokes_settling_oneway", worst, c.wall_s,
                   fmt::format("t_end/tau_p={:.4g} dt_dem/tau_p={:.3g} n_sub={} v_end={:.10g} "
                               "U_t={:.10g}",
                               t_end / kTauP, dt_dem / kTauP, c.scene.n_sub, c.store().vz[0],
                               terminal_velocity()));
}

TEST(CouplingOneWay, StiffSettlingStaysExact) {
  // Δt_LBM = 5 τ_p: dt = (τ − ½) dx²/(3ν) → τ = ½ + 5 τ_p·3ν/dx² = 8/3 at dx = 10 µm. The DEM
  // step is set to the whole fluid step (one sub-step, Δt_DEM = 5 τ_p, allow_unsafe: there are
  // no contacts to resolve), where any explicit drag update is unstable (|1 − Δt/τ_p| > 1). The
  // exponential kicks stay exact: at every fluid step v matches the ODE to 1e-6 relative (as
  // above), and after 30 steps = 150 τ_p (e^{−150} ≈ 0) v = U_t to 1e-10 relative (rounding
  // of a few products per step; a non-exact integrator would leave an O(1) error or diverge).
  Threads one(1);
  const double dx = 10e-6, nu = kMu / kRhoF;
  const double dt_lbm = 5 * kTauP, tau = 0.5 + dt_lbm * 3 * nu / (dx * dx);
  auto c = Coupled::from_text(settling_deck(
      tau, 16, fmt::format("[particles.time_step]\ndt = {:.17g}\nallow_unsafe = true\n", dt_lbm)));
  ASSERT_EQ(c.scene.n_sub, 1);
  ASSERT_NEAR(c.scene.dt / kTauP, 5.0, 1e-9);
  c.initialize();
  const double dt_dem = c.particles().solver().dt();
  ASSERT_GE(dt_dem, kTauP);
  double worst = 0;
  for (int k = 1; k <= 30; ++k) {
    c.run(1);
    const double t = c.particles().solver().time();
    const double ve = settling_velocity(t);
    const double err = std::abs(c.store().vz[0] - ve) / std::abs(ve);
    worst = std::max(worst, err);
    EXPECT_LE(err, 1e-6) << "step " << k << ": v = " << c.store().vz[0] << ", exact " << ve;
    ASSERT_TRUE(std::isfinite(c.store().vz[0]));
  }
  const double terr = std::abs(c.store().vz[0] / terminal_velocity() - 1);
  print_validation("coupling_stokes_settling_stiff", terr, c.wall_s,
                   fmt::format("dt_lbm/tau_p={:.4g} dt_dem/tau_p={:.4g} tau={:.6g} "
                               "ode_rel_error_max={:.3g}",
                               c.scene.dt / kTauP, dt_dem / kTauP, tau, worst));
  EXPECT_LE(terr, 1e-10);
}

// ------------------------------------------------------------------ plane Poiseuille tracers

constexpr double kH = 0.25e-3, kGx = 560.0;  // channel_oneway_2d.toml: H, body force (N/m³)
/// Tracer heights (m): 0.11–0.85 H, at arbitrary sub-cell positions, ≥ 5 dx from the walls so
/// the 4-point stencil is never cut by a wall.
const std::vector<double> kHeights = {27.3e-6, 71.1e-6, 124.4e-6, 168.9e-6, 213.7e-6};

/// A shorter channel_oneway_2d.toml (L = H, 50 × 50 nodes, dx = 5 µm = d/2): non-adhesive
/// particles (Hertz, no contacts: 45 µm apart) at the given heights, list mode.
std::string channel_deck(const std::string& field, const std::string& collision) {
  std::string pos;
  for (std::size_t i = 0; i < kHeights.size(); ++i)
    pos += fmt::format("{}{:.17g}, {:.17g}", i ? ", " : "", 20e-6 + 45e-6 * double(i), kHeights[i]);
  return fmt::format(R"(
[simulation]
dimension = 2
steps = 1
[geometry]
shape = "channel"
length = {H:.17g}
height = {H:.17g}
periodic = ["x"]
cells_across = 50
[fluid]
density = {rf:.17g}
viscosity = {mu:.17g}
tau = 0.8
collision = "{col}"
body_force = [{G:.17g}, 0.0]
initial = "developed"
[particles]
diameter = {d:.17g}
density = {rp:.17g}
[particles.init]
mode = "list"
positions = [{pos}]
[coupling]
mode = "one_way"
fluid_field = "{field}"
interval = "1"          # one drag refresh per fluid step: the runs compared step for step
drag = "stokes"
)",
                     fmt::arg("H", kH), fmt::arg("rf", kRhoF), fmt::arg("mu", kMu),
                     fmt::arg("col", collision), fmt::arg("G", kGx), fmt::arg("d", kD),
                     fmt::arg("rp", kRhoP), fmt::arg("pos", pos), fmt::arg("field", field));
}

/// Plane Poiseuille u(y) = G y (H − y)/(2μ) (walls at y = 0, H: halfway bounce-back).
double poiseuille(double y) {
  return kGx / (2 * kMu) * y * (kH - y);
}

/// Peskin's 4-point function (physics.md §5.5), transcribed here independently of the code.
double peskin4(double r) {
  const double a = std::abs(r);
  if (a <= 1) return (3 - 2 * a + std::sqrt(1 + 4 * a - 4 * a * a)) / 8;
  if (a < 2) return (5 - 2 * a - std::sqrt(-7 + 12 * a - 4 * a * a)) / 8;
  return 0;
}

/// What the 4-point kernel makes of the exact nodal profile at height y: Σ_j φ(ξ − ξ_j) u(y_j),
/// nodes at y_j = (j + ½) dx (x weights sum to 1 and u does not depend on x). For a parabola
/// this is u(y) + ½ u'' m₂ dx², m₂ = Σ φ (ξ − ξ_j)² ≈ 0.52: the kernel's interpolation error.
double kernel_interpolated(double y) {
  const double dx = kH / 50, xi = y / dx;
  const int j0 = int(std::floor(xi - 0.5)) - 1;
  double s = 0;
  for (int j = j0; j < j0 + 4; ++j) s += peskin4(xi - (j + 0.5)) * poiseuille((j + 0.5) * dx);
  return s;
}

/// Fluid steps for a run of `tau_p_count` particle relaxation times.
/// Slot of each particle id.
std::map<std::int64_t, std::size_t> slots_by_id(const dem::ParticleStore& p) {
  std::map<std::int64_t, std::size_t> m;
  for (std::size_t i = 0; i < p.size(); ++i) m[p.id[i]] = i;
  return m;
}

long steps_for(const Coupled& c, double tau_p_count) {
  return long(std::ceil(tau_p_count * kTauP / c.scene.dt));
}

TEST(CouplingOneWay, TracersFollowPoiseuille) {
  // Particles released at rest relax to the fluid velocity as v = u (1 − e^{−t/τ_p}) (the
  // channel is straight: u depends on y only, v_y = 0, so the inertial lag τ_p (u·∇)u vanishes;
  // Stokes drag without Faxén terms). After 20 τ_p the lag e^{−20} = 2e-9 is gone and the
  // residual is the 4-point kernel's interpolation of the parabola, ½ u'' m₂ dx² ≈ −3.7 µm/s,
  // 0.09 % at the centre and 0.2 % at y = 0.11 H (printed as kernel_pred), plus the steady
  // field's own error. So the particle must move at the kernel-interpolated exact profile
  // (computed here) to within the fluid's nodal error, as in LbmFieldMatchesAnalyticField: W_j ≥
  // 0, Σ W_j = 1, so |v − Σ W_j u(y_j)| ≤ max|e_j| + lag·u, asserted ≤ 2 × linf_error·u_max +
  // e^{−t/τ_p}·u (≈ 5e-6 of u_max; measured ≈ 2.4e-6). The old bound, 1 % of the local u, passed
  // with a drag 4× too weak (lag e^{−5} = 0.7 %); a drag halved (lag e^{−10} = 4.5e-5) fails now.
  Threads one(1);
  auto c = Coupled::from_text(channel_deck("steady", "trt"));
  c.initialize();
  const long steps = steps_for(c, 20.0);
  c.run(steps);
  const double t = c.particles().solver().time();
  const auto& p = c.store();
  auto r = c.results();
  const double umax = poiseuille(0.5 * kH), lag = std::exp(-t / kTauP);
  ASSERT_GT(r["linf_error"], 0);
  ASSERT_EQ(p.size(), kHeights.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double u = poiseuille(p.y[i]), uk = kernel_interpolated(p.y[i]);
    const double err = std::abs(p.vx[i] - uk) / uk;
    const double bound = 2 * r["linf_error"] * umax + lag * u;
    const double pred = (uk - u) / u;
    print_validation(fmt::format("coupling_tracer_poiseuille_y{:.3f}H", p.y[i] / kH), err, c.wall_s,
                     fmt::format("v={:.10g} u={:.10g} u_kernel={:.10g} kernel_pred={:.3g} "
                                 "bound_rel={:.3g} lag={:.2g} t/tau_p={:.3g}",
                                 p.vx[i], u, uk, pred, bound / uk, lag, t / kTauP));
    EXPECT_LE(std::abs(p.vx[i] - uk), bound)
        << "particle " << p.id[i] << " at y/H = " << p.y[i] / kH << ": v = " << p.vx[i]
        << ", kernel-interpolated u = " << uk;
    EXPECT_LE(std::abs(p.vy[i]), 1e-9 * u) << "no transverse motion in a straight channel";
  }
}

TEST(CouplingOneWay, LbmFieldMatchesAnalyticField) {
  // The same tracers in the analytic profile (fluid_field = analytic: u(y) at the particle, no
  // kernel) and in the LBM field (steady: developed then frozen; lbm: stepped every step). The
  // LBM particle sees Σ_j W_j u_j = [kernel interpolation of the exact nodal profile] + Σ_j W_j e_j
  // with e_j the fluid's nodal error; W_j ≥ 0 and Σ W_j = 1, so |Σ W_j e_j| ≤ max|e_j| =
  // linf_error·u_max (results of the fluid module). The trajectories (v, and x over the same time
  // as a velocity: Δx/T_eff with T_eff = t − τ_p(1 − e^{−t/τ_p})) must therefore differ by the
  // kernel term (computed here) plus at most the fluid's own error: asserted ≤ 2 × linf_error·
  // u_max (margin for the field's time change in `lbm` mode and the tiny V_p ∇·σ forces).
  // Note: the raw difference is dominated by the kernel term (−3.7 µm/s, O(dx²), any positive
  // kernel has m₂ > 0), not by the fluid error, which is 2e-6 relative for TRT-3/16 (exact
  // Poiseuille, converged to steady_tolerance) — so the raw difference is NOT ≤ 2 × l2_error;
  // it is printed as raw_rel. BGK (slip 2e-4) and the stepped field (initial transient 3e-4)
  // give a fluid error larger than the kernel term.
  Threads one(1);
  auto ref = Coupled::from_text(channel_deck("analytic", "trt"));
  ref.initialize();
  const long steps = steps_for(ref, 20.0);
  ref.run(steps);
  const double t = ref.particles().solver().time();
  const double t_eff = t - kTauP * -std::expm1(-t / kTauP);
  const double umax = poiseuille(0.5 * kH);
  const std::map<std::int64_t, std::size_t> ref_slot = slots_by_id(ref.store());
  struct Variant {
    const char* field;
    const char* collision;
  };
  for (const Variant& v :
       {Variant{"steady", "trt"}, Variant{"steady", "bgk"}, Variant{"lbm", "trt"}}) {
    auto c = Coupled::from_text(channel_deck(v.field, v.collision));
    c.initialize();
    c.run(steps);
    auto r = c.results();
    const double bound = 2 * r["linf_error"] * umax;
    const auto& p = c.store();
    const auto& q = ref.store();
    double worst = 0, raw = 0, worst_x = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::size_t k = ref_slot.at(p.id[i]);
      const double kern = kernel_interpolated(p.y[i]) - poiseuille(p.y[i]);
      const double dv = p.vx[i] - q.vx[k];
      const double dx_as_v = (p.x[i] - q.x[k]) / t_eff;
      worst = std::max(worst, std::abs(dv - kern));
      worst_x = std::max(worst_x, std::abs(dx_as_v - kern));
      const double x0 = 20e-6 + 45e-6 * double(p.id[i]);  // list order = id
      raw = std::max(raw, std::abs(p.x[i] - q.x[k]) / std::abs(q.x[k] - x0));
      EXPECT_LE(std::abs(dv - kern), bound)
          << v.field << "/" << v.collision << " particle " << p.id[i] << ": Δv = " << dv
          << ", kernel term " << kern;
      EXPECT_LE(std::abs(dx_as_v - kern), bound)
          << v.field << "/" << v.collision << " particle " << p.id[i] << ": Δx/T = " << dx_as_v;
    }
    print_validation(
        fmt::format("coupling_lbm_vs_analytic_{}_{}", v.field, v.collision),
        std::max(worst, worst_x) / umax, c.wall_s + ref.wall_s,
        fmt::format("l2_error={:.3g} linf_error={:.3g} bound_rel={:.3g} raw_rel={:.3g} "
                    "kernel_rel_centre={:.3g} steps={}",
                    r["l2_error"], r["linf_error"], bound / umax, raw,
                    (kernel_interpolated(0.5 * kH) - umax) / umax, steps));
  }
}

TEST(CouplingOneWay, CouplingIntervalOverTheLiveField) {
  // coupling.interval = K over a one-way live fluid (fluid_field = "lbm", the drag held per loop
  // step): a loop step is K fluid steps. The fluid, which the particles do not act on, must take
  // exactly the steps it takes at K = 1 (the same bits after the same time). The tracers' drag is
  // refreshed once per loop step, so they see the field up to K − 1 fluid steps late: their
  // velocity at the end may differ from K = 1 by at most what the field at a tracer changes over
  // K − 1 fluid steps, bounded by (K − 1) × the largest change of a K = 1 tracer's velocity over
  // one fluid step in the second half of the run (the developed start relaxes to the lattice's
  // own steady flow over H²/ν = 25 000 fluid steps: the field drifts steadily), times 2 (the
  // held field lags (K − 1)/2 steps on average). Positions: t × that bound. (A drag never
  // refreshed over the run would lag the field by up to 400 fluid steps instead of 3, and a loop
  // step that moved the particles one fluid step only would lose 3/4 of their travel: both far
  // outside these bounds; estimated, not run.)
  Threads one(1);
  constexpr int K = 4;
  constexpr long kFluidSteps = 400;
  const std::vector<std::string> held = {"coupling.drag_update=\"fluid_step\""};
  auto ref = Coupled::from_text(channel_deck("lbm", "trt"), held);
  std::vector<std::string> set = held;
  set.push_back(fmt::format("coupling.interval={}", K));
  auto c = Coupled::from_text(channel_deck("lbm", "trt"), set);
  ref.initialize();
  c.initialize();
  ASSERT_NEAR(c.scene.dt, K * ref.scene.dt, 1e-15 * c.scene.dt);
  double step_change = 0;  // largest |Δv| of a K = 1 tracer over one fluid step, second half
  std::vector<double> last(ref.store().size());
  for (long n = 0; n < kFluidSteps; ++n) {
    ref.run(1);
    const auto& q = ref.store();
    for (std::size_t i = 0; i < q.size(); ++i) {
      if (n >= kFluidSteps / 2) step_change = std::max(step_change, std::abs(q.vx[i] - last[i]));
      last[i] = q.vx[i];
    }
  }
  c.run(kFluidSteps / K);
  const double t = ref.particles().solver().time();
  EXPECT_NEAR(c.particles().solver().time(), t, 1e-12 * t);
  // The fluid: the same bits.
  auto rr = ref.results(), rc = c.results();
  auto sr = ref.series(), sc = c.series();
  for (const char* k : {"l2_error", "linf_error", "flux_error"}) EXPECT_EQ(rc.at(k), rr.at(k)) << k;
  for (const char* k : {"mean_velocity", "max_velocity", "mass"})
    EXPECT_EQ(sc.at(k), sr.at(k)) << k;
  // The tracers.
  const double bound_v = 2.0 * (K - 1) * step_change, bound_x = t * bound_v;
  ASSERT_GT(step_change, 0.0);
  const std::map<std::int64_t, std::size_t> ref_slot = slots_by_id(ref.store());
  const auto& p = c.store();
  const auto& q = ref.store();
  ASSERT_EQ(p.size(), q.size());
  double worst_v = 0, worst_x = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t k = ref_slot.at(p.id[i]);
    worst_v = std::max(worst_v, std::abs(p.vx[i] - q.vx[k]));
    worst_x = std::max(worst_x, std::abs(p.x[i] - q.x[k]));
    EXPECT_LE(std::abs(p.vx[i] - q.vx[k]), bound_v) << "particle " << p.id[i];
    EXPECT_LE(std::abs(p.x[i] - q.x[k]), bound_x) << "particle " << p.id[i];
    EXPECT_EQ(p.y[i], q.y[k]) << "particle " << p.id[i] << ": no cross-stream force";
  }
  const double umax = poiseuille(0.5 * kH);
  print_validation(
      "coupling_interval_one_way_lbm", worst_v / umax, c.wall_s + ref.wall_s,
      fmt::format("interval={} fluid_steps={} dv_over_bound={:.3g} "
                  "dx_over_bound={:.3g} step_change_rel={:.3g}",
                  K, kFluidSteps, worst_v / bound_v, worst_x / bound_x, step_change / umax));
}

// ------------------------------------------------------------------ ε at walls (two-way)

struct WallCase {
  std::string name;
  std::string deck;  ///< "": duct_deck(pos); "pipe": pipe_twoway_3d.toml with overrides
  std::vector<double> pos;
};

/// 3D duct, 10 × 10 × 10 nodes (dx = 10 µm = d_p, the paper's 3D mesh), periodic along x,
/// fluid at rest, one frozen particle.
std::string duct_deck(const std::vector<double>& pos) {
  return fmt::format(R"(
[simulation]
dimension = 3
steps = 1
[geometry]
shape = "duct"
length = 100e-6
height = 100e-6
width = 100e-6
periodic = ["x"]
cells_across = 10
[fluid]
tau = 0.8
[particles]
diameter = {d:.17g}
density = {rp:.17g}
[particles.init]
mode = "list"
positions = [{x:.17g}, {y:.17g}, {z:.17g}]
motion = ["frozen"]
[coupling]
mode = "two_way"
drag = "beetstra"
)",
                     fmt::arg("d", kD), fmt::arg("rp", kRhoP), fmt::arg("x", pos[0]),
                     fmt::arg("y", pos[1]), fmt::arg("z", pos[2]));
}

TEST(CouplingTwoWayEps, FrozenParticleOnWallKeepsItsVolume) {
  // ε_j = 1 − Σ_p V_p W_j/ΔV with W renormalised over fluid nodes and a filter with zero flux
  // into walls (physics.md §5.5): Σ_fluid (1 − ε) ΔV = V_p exactly, whatever the wall cuts from
  // the stencil. Tolerance 1e-12 relative: the sum of a few hundred weights in double precision
  // (and 1 − (1 − a) per node) is exact to ~1e-14; a lost stencil node costs ≥ 1e-3.
  // Also: no solid node carries ε ≠ 1, no clamping (ε ≥ eps_min, else volume is lost by design),
  // and the same after two fluid steps (frozen: the deposit is redone at the same position).
  Threads one(1);
  const double r = 0.5 * kD, R = 0.125e-3;  // pipe_twoway_3d.toml: R, dx = 10 µm
  const double rho = R - r;                 // centre of a sphere touching the pipe wall
  std::vector<WallCase> cases = {
      {"duct_flat_wall", "", {43.7e-6, r, 51.3e-6}},
      {"duct_corner", "", {43.7e-6, r, r}},
      {"duct_top_wall_x_seam", "", {0.3e-6, 100e-6 - r, 48.9e-6}},
      {"pipe_curved_wall_0.37rad",
       "pipe",
       {131.3e-6, R + rho * std::cos(0.37), R + rho * std::sin(0.37)}},
      {"pipe_curved_wall_diagonal_x_seam",
       "pipe",
       {249.6e-6, R - rho * std::cos(kPi / 4), R + rho * std::sin(kPi / 4)}},
  };
  struct Kern {
    const char* kernel;
    int passes;
  };
  for (const WallCase& wc : cases) {
    for (const Kern& k : {Kern{"peskin4", 4}, Kern{"peskin4", 0}, Kern{"hat", 0}}) {
      const std::vector<std::string> set = {fmt::format("coupling.kernel=\"{}\"", k.kernel),
                                            fmt::format("coupling.filter_passes={}", k.passes)};
      auto c = wc.deck.empty() ? Coupled::from_text(duct_deck(wc.pos), set)
                               : Coupled::from_file("pipe_twoway_3d.toml", [&] {
                                   auto s = set;
                                   s.push_back("particles.init.mode=\"list\"");
                                   s.push_back(
                                       fmt::format("particles.init.positions=[{:.17g}, {:.17g}, "
                                                   "{:.17g}]",
                                                   wc.pos[0], wc.pos[1], wc.pos[2]));
                                   s.push_back("particles.init.motion=[\"frozen\"]");
                                   return s;
                                 }());
      c.initialize();
      ASSERT_EQ(c.store().size(), 1u);
      ASSERT_TRUE(c.store().flags[0] & dem::kFrozen);
      double worst = 0;
      for (int round = 0; round < 2; ++round) {
        if (round == 1) c.run(2);
        const fluid::GridView g = c.fluid().grid();
        const fluid::ExchangeFields* ex = c.fluid().exchange();
        ASSERT_NE(ex, nullptr);
        const double dV = g.dx * g.dx * g.dx;
        double vol = 0;
        long solid_with_eps = 0;
        for (std::size_t b = 0; b < ex->eps.size(); ++b) {
          if (g.fluid[b])
            vol += (1 - ex->eps[b]) * dV;
          else if (ex->eps[b] != 1.0)
            ++solid_with_eps;
        }
        const double err = std::abs(vol - kVp) / kVp;
        worst = std::max(worst, err);
        EXPECT_LE(err, 1e-12) << wc.name << " " << k.kernel << "+" << k.passes << " round " << round
                              << ": Σ(1−ε)ΔV = " << vol << ", V_p = " << kVp;
        EXPECT_EQ(solid_with_eps, 0) << wc.name;
        EXPECT_EQ(c.results()["coupling_clamps"], 0.0) << wc.name;
      }
      print_validation(
          fmt::format("coupling_wall_volume_{}_{}{}", wc.name, k.kernel, k.passes), worst, c.wall_s,
          fmt::format("eps_min={:.4g} Vp_over_dV={:.4g}", c.results()["coupling_eps_min"],
                      kVp / std::pow(c.fluid().grid().dx, 3)));
    }
  }
}

}  // namespace
}  // namespace lbdem::coupling::testing
