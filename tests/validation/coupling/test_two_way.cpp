// Two-way coupling validation (physics.md §3.2, §3.4, §5.8, §5.9, §6). Every case is a fully
// periodic box (no walls), so each has a closed-form answer:
//   - momentum with explicit exchange: total momentum (fluid Σfc + particles Σmv) changes by
//     exactly the external impulse (body force on the fluid, gravity on the particles);
//   - semi-implicit exchange: the only defect is the documented −β(u^{n+1} − u^n) term, bounded
//     by the coupling number times the step change of the node forcing and of the fluid
//     velocity (O(Δt), zero in a steady state);
//   - Stokes settling of one sphere (Hasimoto's periodic array) with and without the
//     self-induced velocity correction, at dx/d_p = 2, 1, 0.5;
//   - hindered settling of a simple-cubic suspension: v = U_t/F_total(φ_s), the closure's own
//     prediction (the model-A convention test of physics.md §6);
//   - fixed bed: body-force drive against the closure's fixed-bed pressure drop, over dx/d_p;
//   - a stiff bed (ε = 0.36, τ = 0.51) stays stable for 10⁴ steps.
// Grids are a few thousand to 33 000 nodes: one OpenMP thread is the fastest there and does not
// depend on the load of a shared machine (spinning OpenMP barriers are slowed 100-fold when the
// two cores are busy); test_coupling_conservation.cpp checks 1 vs 2 threads.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "coupled_case.hpp"
#include "lbdem/coupling/kernels/drag.hpp"
#include "lbdem/coupling/kernels/filter.hpp"

namespace lbdem::coupling::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRhoF = 1000, kMu = 1e-3, kNu = kMu / kRhoF, kG = 9.81;

/// A fully periodic cube of n³ nodes of spacing dx; `body` adds the module tables.
std::string box_deck(int n, double dx, const std::string& body) {
  return periodic_box(n, n, dx, "[output]\nvtk = false\n" + body);
}

/// particles.init lines of a simple-cubic lattice of m³ spheres, spacing ell, cell centres
/// (k + ½)·ell, in list mode (so that d > ell, overlapping frozen spheres, is possible).
std::string lattice_list(int m, double ell, bool frozen) {
  std::string pos, motion;
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) {
        pos += fmt::format("{}{:.17g}, {:.17g}, {:.17g}", pos.empty() ? "" : ", ", (i + 0.5) * ell,
                           (j + 0.5) * ell, (k + 0.5) * ell);
        motion += fmt::format("{}\"{}\"", motion.empty() ? "" : ", ", frozen ? "frozen" : "free");
      }
  return fmt::format("mode = \"list\"\nallow_overlap = true\npositions = [{}]\nmotion = [{}]\n",
                     pos, motion);
}

double sphere_volume(double r) {
  return 4.0 / 3.0 * kPi * r * r * r;
}

/// Lattice → SI factors of the scene's fluid.
struct Units {
  double momentum;  ///< kg m/s per lattice momentum unit (Σfc): ρ_f dx⁴/dt
  double force;     ///< N per lattice force: ρ_f dx⁴/dt²
  double velocity;  ///< m/s per lattice velocity: dx/dt
  explicit Units(const fluid::GridView& g)
      : momentum(g.rho_f * std::pow(g.dx, 4) / g.dt),
        force(g.rho_f * std::pow(g.dx, 4) / (g.dt * g.dt)),
        velocity(g.dx / g.dt) {}
};

/// Total momenta, SI: the fluid's conserved lattice momentum Σ_nodes Σ_i f_i c_i of the stored
/// (post-streaming) populations, and Σ m v of the particles.
struct Momenta {
  std::array<double, 3> fluid{}, particles{};
  double total(int a) const { return fluid[a] + particles[a]; }
};

Momenta momenta(Coupled& c) {
  Momenta m;
  const Units u(c.fluid().grid());
  const auto pf = c.fluid().momentum();
  for (int a = 0; a < 3; ++a) m.fluid[a] = pf[a] * u.momentum;
  const auto& p = c.store();
  for (std::size_t i = 0; i < p.size(); ++i) {
    m.particles[0] += p.m[i] * p.vx[i];
    m.particles[1] += p.m[i] * p.vy[i];
    m.particles[2] += p.m[i] * p.vz[i];
  }
  return m;
}

/// scene.step() split where the tests measure: pre_step of every module, the particles'
/// n_sub sub-steps, the coupling's exchange, then (after the caller's look) the fluid step.
/// Timed into c.wall_s; the watchdog runs every 100 steps as in Coupled::run.
struct SplitStep {
  Coupled& c;
  std::chrono::steady_clock::time_point t0{};
  void pre() {
    t0 = std::chrono::steady_clock::now();
    for (scene::Module* m : c.scene.all()) m->pre_step();
  }
  void particles_and_coupling() {
    for (long k = 0; k < c.scene.n_sub; ++k) c.scene.particles->step();
    c.scene.coupling->step();
  }
  void fluid() {
    c.scene.fluid->step();
    for (scene::Module* m : c.scene.all()) m->post_step();
    ++c.steps_done;
    if (c.steps_done % 100 == 0)
      for (scene::Module* m : c.scene.all()) m->check_health(c.steps_done);
    c.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

/// External impulse per loop step on the particles (SI): gravity m g Δt, buoyancy −ρ_f V_p g Δt
/// (coupling.buoyancy) and, with stress forces on, the drive's share V_p ρ_f G Δt (the fluid's
/// body force stands for a pressure gradient, −∇p = ρ_f G, which model A applies to both phases:
/// ε ρ_f G to the fluid, V_p ρ_f G to each particle, not spread back; coupling_module.cpp).
std::array<double, 3> particle_impulse(Coupled& c, bool buoyancy, bool drive) {
  const fluid::GridView g = c.fluid().grid();
  const auto& gv = c.particles().config().gravity;
  const double gr[3] = {gv.x, gv.y, gv.z};
  const double cf = g.rho_f * g.dx / (g.dt * g.dt);  // lattice force density → N/m³
  std::array<double, 3> I{0, 0, 0};
  const auto& p = c.store();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & (dem::kFrozen | dem::kDriven)) continue;
    const double vp = sphere_volume(p.r[i]);
    for (int a = 0; a < 3; ++a)
      I[a] += (p.m[i] * gr[a] - (buoyancy ? kRhoF * vp * gr[a] : 0.0) +
               (drive ? vp * g.G[a] * cf : 0.0)) *
              g.dt;
  }
  return I;
}

// ------------------------------------------------------------------ 1. momentum, explicit

/// The momentum box of cases 1 and 2: 16³ nodes (dx = 10 µm), 40 random 10 µm spheres
/// (ε ≥ 0.99) with random velocities (rms 2 mm/s, net momentum kept) and gravity with a
/// sideways part, a body force on the fluid along all three axes.
std::string momentum_box(const std::string& exchange, bool stress) {
  return box_deck(
      16, 10e-6,
      fmt::format(R"(
[fluid]
tau = 0.8
body_force = [1000.0, -400.0, 200.0]
[particles]
diameter = 10e-6
density = 2600.0
gravity = [3.0, 5.0, -9.81]
restitution = 0.2
[particles.init]
mode = "random"
count = 40
velocity_rms = 2e-3
zero_momentum = false
[coupling]
mode = "two_way"
exchange = "{exchange}"
kernel = "peskin4"
filter_passes = 2
self_correction = "off"
stress_forces = {stress}
)",
                  fmt::arg("exchange", exchange), fmt::arg("stress", stress ? "true" : "false")));
}

struct MomentumRun {
  double error = 0;     ///< max over steps of |ΔP − I| / (|I| + Σ m|v₀|)
  double defect_N = 0;  ///< |ΔP − I| at the end, N s
  double wall_s = 0;
  long n_sub = 0;
};

/// Explicit exchange: every step, the total momentum must change by the fluid's body-force
/// impulse Σ_nodes ρ ε G (Guo–Zhao: the force density the collision applies is ρεG + f; f, the
/// spread particle impulse, cancels the particles' drag impulse exactly) plus the particles'
/// external impulse. Bookkeeping: momentum() is Σfc of the stored populations, i.e. the
/// pre-collision moment of the next step; a collision with force F turns Σfc into Σf*c = Σfc + F
/// (ρu = Σfc + F/2 and the post-collision moment is ρu + F/2), streaming in a periodic box keeps
/// it. So the difference of two momentum() readings is exactly the sum of the forces of the
/// steps between them, without any half-force correction; the particles' Σmv is read at the same
/// instants (after their sub-steps of that loop step).
MomentumRun run_momentum(bool stress, const std::vector<std::string>& set, long steps) {
  Coupled c = Coupled::from_text(momentum_box("explicit", stress), set);
  c.initialize();
  const fluid::GridView g = c.fluid().grid();
  const Units un(g);
  const Momenta m0 = momenta(c);
  double scale0 = 0;
  for (std::size_t i = 0; i < c.store().size(); ++i)
    scale0 += c.store().m[i] *
              std::sqrt(c.store().vx[i] * c.store().vx[i] + c.store().vy[i] * c.store().vy[i] +
                        c.store().vz[i] * c.store().vz[i]);
  std::array<double, 3> applied{0, 0, 0};
  std::vector<double> rho, u;
  MomentumRun r;
  r.n_sub = c.scene.n_sub;
  SplitStep s{c};
  for (long n = 0; n < steps; ++n) {
    s.pre();
    s.particles_and_coupling();
    // the density and ε the coming collision sees
    c.fluid().fields(rho, u);
    const fluid::ExchangeFields& ex = *c.fluid().exchange();
    double If[3] = {0, 0, 0};
    for (std::size_t b = 0; b < rho.size(); ++b)
      for (int a = 0; a < 3; ++a) If[a] += rho[b] * ex.eps[b] * g.G[a];
    const auto Ip = particle_impulse(c, false, stress);
    s.fluid();
    for (int a = 0; a < 3; ++a) applied[a] += If[a] * un.momentum + Ip[a];
    const Momenta m1 = momenta(c);
    double num = 0, den = 0;
    for (int a = 0; a < 3; ++a) {
      const double d = m1.total(a) - m0.total(a) - applied[a];
      num += d * d;
      den += applied[a] * applied[a];
    }
    r.defect_N = std::sqrt(num);
    r.error = std::max(r.error, std::sqrt(num) / (std::sqrt(den) + scale0));
  }
  r.wall_s = c.wall_s;
  return r;
}

// Tolerance 1e-12: populations are doubles (stored as f − w); what is not exact is round-off in
// the collision, the spreading and the sums over 4096 nodes, ~1e-16 per step and operation,
// measured 5e-15 after 200 steps. A missing force of one part in 10¹² of the budget fails.
constexpr double kMomentumTol = 1e-12;

TEST(TwoWayValidation, MomentumExplicitExact) {
  // Drag-only exchange (stress_forces = false): body force on the fluid, gravity and contacts on
  // the particles, drag impulses integrated exactly over the sub-steps and spread back.
  Threads one(1);
  const MomentumRun r = run_momentum(false, {}, 200);
  print_validation("two_way_momentum_explicit", r.error, r.wall_s,
                   fmt::format("steps=200 n_sub={} particles=40 stress_forces=off", r.n_sub));
  EXPECT_LE(r.error, kMomentumTol);
}

TEST(TwoWayValidation, MomentumExplicitWithStressForces) {
  // Same with the model-A stress forces V_p ∇·σ on (the default): they are spread back too, so
  // the total must still change by the external impulse only (the drive's particle share
  // V_p ρ_f G counted as external).
  Threads one(1);
  const MomentumRun r = run_momentum(true, {}, 200);
  print_validation("two_way_momentum_explicit_stress", r.error, r.wall_s,
                   fmt::format("steps=200 n_sub={} defect_Ns={:.3g}", r.n_sub, r.defect_N));
  // The stress impulse is accumulated by the DEM's kicks with the drag impulse (J), so the
  // exchange is exact with stress forces too (a lag of ½Δt_DEM·Σ(fr^{n−1} − fr^n) was found
  // here when the coupling spread its cached force × Δt instead).
  EXPECT_LE(r.error, kMomentumTol);
}

// ------------------------------------------------------------------ 2. semi-implicit defect

/// Semi-implicit exchange: the fluid receives S_b + kb_b(u^n_b − u^{n+1}_b) per node, S_b the
/// spread particle impulse, kb = β/ε, u^n the velocity the particles saw (fields at pre_step)
/// and u^{n+1} the implicit velocity of the coming collision. The fluid's share of the momentum
/// is short by D = Σ_b kb_b(u^{n+1}_b − u^n_b) per step; the coupling gives D to the particles
/// (each its β-weighted interpolation of (u^{n+1} − u^n)/ε, coupling_module.cpp return_defect),
/// so the total momentum changes by the external impulse only, to round-off (identity). Its size:
/// u^n is computed from the populations j^n with the previous exchange fields, u^{n+1} from the
/// same j^n with the new ones, (ρ + ½kb)u = j + ½(X + kb u_prev) with X = ρεG + S the node's
/// explicit force and u_prev the previous pre-step velocity. Subtracting the two gives, per node (c
/// = kb/ρ, the local coupling number βΔt/(ρε)),
///   D_b^n = r_b [ΔX_b^n + kb_b^{n−1}(u_b^n − u_b^{n−1})],  r = c/(2 + c),  ΔX^n = X^n − X^{n−1},
/// hence |D^n| ≤ B^n = r_max [Σ_b|ΔX_b^n| + Σ_b kb_b^{n−1}|u_b^n − u_b^{n−1}|]: the coupling number
/// times the step-to-step change of the node forcing (the spread impulse, and the body force where
/// ε moves) plus β times the fluid's own acceleration over a step. Both are O(Δt) relative to
/// the exchanged impulse (≈ Δt/T_forcing), and both vanish in a steady state.
struct DefectRun {
  double max_rel = 0;       ///< max over steps of |D|/Σ|S|
  double first_rel = 0;     ///< |D|/Σ|S| of step 0
  double end_rel = 0;       ///< |D|/Σ|S| of the last step
  double identity = 0;      ///< max |ΔP − I| / Σ|S|: D returned to the particles (round-off)
  double bound_ratio = 0;   ///< max |D|/B
  double coupling_max = 0;  ///< max c = kb/ρ
  double wall_s = 0;
};

DefectRun run_defect(Coupled& c, long steps, bool buoyancy, bool hold) {
  const fluid::GridView g = c.fluid().grid();
  const Units un(g);
  const Index nbox = Index(g.n[0]) * g.n[1] * g.n[2];
  // hold_suspension's uniform force per node (lattice), −W/N_nodes: constant, not part of S
  double hold_node[3] = {0, 0, 0};
  if (hold) {
    const auto Ip = particle_impulse(c, buoyancy, false);  // W Δt
    for (int a = 0; a < 3; ++a) hold_node[a] = -Ip[a] / un.momentum / double(nbox);
  }
  std::vector<double> rho, u0, u0_prev, rho1, u1, X(3 * nbox, 0.0), X_prev(3 * nbox, 0.0);
  std::vector<double> kb_prev(nbox, 0.0);
  {  // before the first step: the initial exchange fields (ε, no particle force, kb = 0)
    c.fluid().fields(rho, u0_prev);
    const fluid::ExchangeFields& ex = *c.fluid().exchange();
    for (Index b = 0; b < nbox; ++b)
      for (int a = 0; a < 3; ++a) X_prev[3 * b + a] = rho[b] * ex.eps[b] * g.G[a];
  }
  Momenta m0 = momenta(c);
  DefectRun r;
  SplitStep s{c};
  for (long n = 0; n < steps; ++n) {
    s.pre();
    c.fluid().fields(rho, u0);  // u^n: what node_fields() gave the particles
    s.particles_and_coupling();
    c.fluid().fields(rho1, u1);  // u^{n+1}: the implicit velocity the collision will use
    const fluid::ExchangeFields& ex = *c.fluid().exchange();
    double If[3] = {0, 0, 0}, D[3] = {0, 0, 0}, E = 0, dX = 0, acc = 0, rmax = 0;
    for (Index b = 0; b < nbox; ++b) {
      double s2 = 0, x2 = 0, a2 = 0;
      const double f[3] = {ex.fx[b], ex.fy[b], ex.fz[b]};
      for (int a = 0; a < 3; ++a) {
        const std::size_t k = 3 * std::size_t(b) + a;
        If[a] += rho1[b] * ex.eps[b] * g.G[a] + hold_node[a];
        D[a] += ex.kb[b] * (u1[k] - u0[k]);
        const double spread = f[a] - hold_node[a] - ex.kb[b] * u0[k];
        X[k] = spread + rho1[b] * ex.eps[b] * g.G[a];
        s2 += spread * spread;
        x2 += (X[k] - X_prev[k]) * (X[k] - X_prev[k]);
        a2 += (u0[k] - u0_prev[k]) * (u0[k] - u0_prev[k]);
      }
      E += std::sqrt(s2);
      dX += std::sqrt(x2);
      acc += kb_prev[b] * std::sqrt(a2);
      kb_prev[b] = ex.kb[b];
      const double cb = ex.kb[b] / rho1[b];
      rmax = std::max(rmax, cb / (2 + cb));
      r.coupling_max = std::max(r.coupling_max, cb);
    }
    X_prev.swap(X);
    u0_prev.swap(u0);
    const double B = rmax * (dX + acc);
    const auto Ip = particle_impulse(c, buoyancy, false);
    s.fluid();
    const Momenta m1 = momenta(c);
    double dnorm = 0, idn = 0;
    for (int a = 0; a < 3; ++a) {
      const double dP = (m1.total(a) - m0.total(a) - Ip[a]) / un.momentum - If[a];
      idn += dP * dP;  // total momentum against the external impulse: exact
      dnorm += D[a] * D[a];
    }
    m0 = m1;
    const double rel = std::sqrt(dnorm) / E;
    if (n == 0) r.first_rel = rel;
    r.end_rel = rel;
    r.max_rel = std::max(r.max_rel, rel);
    r.identity = std::max(r.identity, std::sqrt(idn) / E);
    // B bounds Σ_b|D_b| ≥ |Σ_b D_b| rigorously; 1e-12 E covers the round-off of D itself
    r.bound_ratio = std::max(r.bound_ratio, std::sqrt(dnorm) / (B + 1e-12 * E));
  }
  r.wall_s = c.wall_s;
  return r;
}

/// A simple-cubic suspension with spacing 2 dx: Peskin's 4-point function deposits exactly
/// uniformly on it (Σ_j even φ(r − j) = Σ_j odd φ(r − j) = ½ for every r), so ε, β and the spread
/// force are uniform and constant once the particles settle steadily, whatever their position.
std::string lattice_suspension(int n, double dx, double phi, const std::string& drag, double tau,
                               const std::string& extra) {
  const double ell = 2 * dx, d = ell * std::cbrt(6 * phi / kPi);
  const double dt = (tau - 0.5) * dx * dx / (3 * kNu);
  return box_deck(n, dx,
                  fmt::format(R"(
[fluid]
tau = {tau}
[particles]
diameter = {d:.17g}
density = 2600.0
gravity = [0.0, 0.0, -9.81]
restitution = 0.1
[particles.time_step]
dt = {dtp:.17g}
allow_unsafe = true
[particles.init]
{init}
[coupling]
mode = "two_way"
drag = "{drag}"
kernel = "peskin4"
buoyancy = true
hold_suspension = true
{extra}
)",
                              fmt::arg("tau", tau), fmt::arg("d", d), fmt::arg("dtp", dt / 2),
                              fmt::arg("init", lattice_list(n / 2, ell, false)),
                              fmt::arg("drag", drag), fmt::arg("extra", extra)));
}

TEST(TwoWayValidation, MomentumSemiImplicitDefect) {
  Threads one(1);
  // (a) the momentum box (drag-only exchange, as in MomentumExplicitExact): a transient that
  //     never becomes steady (random velocities relaxing, the whole system accelerated by the
  //     body force and gravity).
  {
    Coupled c = Coupled::from_text(momentum_box("semi_implicit", false));
    c.initialize();
    const DefectRun r = run_defect(c, 200, false, false);
    print_validation(
        "two_way_semi_implicit_defect_transient", r.max_rel, r.wall_s,
        fmt::format("steps=200 first={:.3g} end={:.3g} coupling_number={:.3g} "
                    "identity={:.3g} defect/bound={:.3g}",
                    r.first_rel, r.end_rel, r.coupling_max, r.identity, r.bound_ratio));
    // the defect −Σ kb (u^{n+1} − u^n) is given to the particles: the total momentum changes
    // by the external impulse to round-off, per step relative to that step's Σ|S| (measured
    // 1.8e-12 at a step where Σ|S| is small; without the return 1.9e-3)
    EXPECT_LE(r.identity, 1e-10);
    // and never exceeds the bound B (coupling number × forcing change + fluid acceleration)
    EXPECT_LE(r.bound_ratio, 1.0 + 1e-9);
    // O(Δt): here c ≤ 0.06 (r ≤ 0.03) and the forcing changes by a few % per step (particles
    // relax in τ_p ≈ 1.4 fluid steps, the fluid accelerates under G), so a few 1e-3 (measured
    // 1.9e-3); 2e-2 is below r_max only at the first step, where S jumps from 0 (B = r Σ|S|),
    // and fails if the defect were O(c) every step (e.g. the implicit term acting on u, not Δu).
    EXPECT_LE(r.max_rel, 2e-2);
    EXPECT_GT(r.max_rel, 0.0);  // semi-implicit really is in use
  }
  // (b) steady state: a settling simple-cubic suspension (φ = 0.1, Stokes drag, hold_suspension,
  //     no net external force): after the transient the exchange is steady and the defect
  //     vanishes to round-off, from O(c) in the first step.
  {
    Coupled c = Coupled::from_text(lattice_suspension(
        8, 10e-6, 0.1, "stokes", 1.0, "self_correction = \"off\"\nstress_forces = false"));
    c.initialize();
    const DefectRun r = run_defect(c, 300, true, true);
    print_validation(
        "two_way_semi_implicit_defect_steady", r.end_rel, r.wall_s,
        fmt::format("steps=300 first={:.3g} max={:.3g} coupling_number={:.3g} "
                    "identity={:.3g} defect/bound={:.3g}",
                    r.first_rel, r.max_rel, r.coupling_max, r.identity, r.bound_ratio));
    EXPECT_LE(r.identity, 1e-10);  // measured 1.2e-14 (without the return 0.088)
    EXPECT_LE(r.bound_ratio, 1.0 + 1e-9);
    EXPECT_GE(r.first_rel, 1e-3);  // a real transient defect at the start ...
    EXPECT_LE(r.end_rel, 1e-10);   // ... that is gone in the steady state
  }
}

/// Issue 17, item 0: over a whole transient, not only per step. 216 spheres settle under gravity
/// in a fully periodic 8³ box (dx = 10 µm) with hold_suspension (the fluid carries the opposite of
/// the net weight: no net external force, the total momentum Σfc + Σmv is constant), Beetstra,
/// the default semi-implicit exchange, random positions at solid fraction 0.15 and 0.25. Before
/// the defect was returned, the box kept a net momentum of 3–26 % of the particles' after the
/// transient, and it never decayed. Now the accumulated change of the total momentum over 1 200
/// fluid steps must be round-off against the impulse exchanged over them, Σ_n |F_n| Δt:
/// ≤ 1e-10 (sums of ~500 node and 216 particle terms per step, 1 200 steps: ~1e-13 expected).
std::string settling_suspension(double phi, const std::string& extra = "") {
  const int n = 8;
  const double dx = 10e-6, L = n * dx, vp = phi * L * L * L / 216;
  return box_deck(n, dx,
                  fmt::format(R"(
[fluid]
tau = 0.8
[particles]
diameter = {d:.17g}
density = 2600.0
gravity = [0.0, 0.0, -9.81]
restitution = 0.2
[particles.init]
mode = "random"
count = 216
[coupling]
mode = "two_way"
drag = "beetstra"
buoyancy = true
hold_suspension = true
{extra}
)",
                              fmt::arg("d", std::cbrt(6 * vp / kPi)), fmt::arg("extra", extra)));
}

/// The accumulated drift of the total momentum over `fluid_steps` against the impulse exchanged.
struct RunDrift {
  double err = 0, drift = 0, p_particles = 0, exchanged = 0;
};
RunDrift run_drift(Coupled& c, long fluid_steps) {
  const fluid::GridView g = c.fluid().grid();
  const double T = c.scene.dt;  // a loop step: the coupling interval's fluid steps
  const long loops = std::lround(double(fluid_steps) * g.dt / T);
  const Momenta m0 = momenta(c);
  RunDrift r;
  for (long n = 0; n < loops; ++n) {
    c.run(1);
    const auto row = c.series();
    r.exchanged += std::hypot(row.at("coupling_force_x"), row.at("coupling_force_y"),
                              row.at("coupling_force_z")) *
                   T;
    const Momenta m = momenta(c);
    r.drift =
        std::hypot(m.total(0) - m0.total(0), m.total(1) - m0.total(1), m.total(2) - m0.total(2));
    r.p_particles = std::hypot(m.particles[0], m.particles[1], m.particles[2]);
  }
  r.err = r.drift / r.exchanged;
  return r;
}

/// Issue 17, item 2: a coupling interval over the live fluid (several fluid steps per loop step,
/// the drag held over it). The fluid receives the particles' impulse of the interval spread over
/// its steps, and the implicit term's momentum (its anchor held over the interval) is returned
/// from the fluid's own sums of the velocities its collisions used: the same round-off bound as
/// one step per exchange. Explicit exchange too, where its coupling number over the interval
/// allows it: φ = 0.15 has 2.4 per fluid step here (unstable at any interval), φ = 0.01 0.41,
/// so 2 fluid steps per interval (0.82).
TEST(TwoWayValidation, MomentumExactOverATransientWithACouplingInterval) {
  Threads one(1);
  for (const std::string exchange : {"semi_implicit", "explicit"}) {
    const bool ex = exchange == "explicit";
    const long M = ex ? 2 : 4;
    Coupled c = Coupled::from_text(settling_suspension(
        ex ? 0.01 : 0.15,
        fmt::format("drag_update = \"fluid_step\"\ninterval = \"{}\"\nexchange = \"{}\"", M,
                    exchange)));
    c.initialize();
    ASSERT_EQ(c.scene.coupling->loop_interval(), M);
    const RunDrift r = run_drift(c, 1200);
    print_validation(fmt::format("two_way_interval_momentum_run_{}", exchange), r.err, c.wall_s,
                     fmt::format("fluid_steps=1200 interval={} drift_Ns={:.3g} particles_Ns={:.3g} "
                                 "exchanged_Ns={:.3g}",
                                 M, r.drift, r.p_particles, r.exchanged));
    EXPECT_LE(r.err, 1e-10) << exchange;
    EXPECT_GT(r.p_particles, 1e3 * r.drift) << "the particles settle: a real transient";
  }
}

TEST(TwoWayValidation, MomentumSemiImplicitExactOverATransient) {
  Threads one(1);
  for (const double phi : {0.15, 0.25}) {
    Coupled c = Coupled::from_text(settling_suspension(phi));
    c.initialize();
    const fluid::GridView g = c.fluid().grid();
    const Momenta m0 = momenta(c);
    double exchanged = 0, p_particles = 0, drift = 0;
    const long steps = 1200;
    for (long n = 0; n < steps; ++n) {
      c.run(1);
      const auto row = c.series();
      exchanged += std::hypot(row.at("coupling_force_x"), row.at("coupling_force_y"),
                              row.at("coupling_force_z")) *
                   g.dt;
      const Momenta m = momenta(c);
      drift =
          std::hypot(m.total(0) - m0.total(0), m.total(1) - m0.total(1), m.total(2) - m0.total(2));
      p_particles = std::hypot(m.particles[0], m.particles[1], m.particles[2]);
    }
    const double err = drift / exchanged;
    print_validation(fmt::format("two_way_semi_implicit_momentum_run_phi{:g}", phi), err, c.wall_s,
                     fmt::format("steps={} n_sub={} drift_Ns={:.3g} particles_Ns={:.3g} "
                                 "exchanged_Ns={:.3g}",
                                 steps, c.scene.n_sub, drift, p_particles, exchanged));
    EXPECT_LE(err, 1e-10) << "phi " << phi;
    EXPECT_GT(p_particles, 1e3 * drift) << "the particles settle: a real transient";
  }
}

// ------------------------------------------------------------------ 3. Stokes settling

/// One sphere settling under gravity (buoyancy on) in a periodic cube with hold_suspension
/// (the fluid carries the opposite of the net weight: zero total momentum, the periodic
/// counterpart of a container). Reference: Stokes' U_t = (ρ_p − ρ_f) g d²/(18μ) corrected for
/// the periodic images (Hasimoto 1959, simple cubic array): U = U_t (1 − 2.837 a/L + 4.19 (a/L)³).
/// The two-way drag sees the fluid its own reaction has set moving, u' = M F at the particle;
/// without the correction (§5.9) it settles too fast by 1 + K M_true with K = 3πμd:
///   v_off/U_t = H(a/L) + K M_true,   v_on/U_t = H(a/L) + K (M_true − M),  M = C/(μσ).
/// So the off run measures the production kernel's self-mobility, C_cal = (v_off/U_t − H)σ/(3πd),
/// reported beside the default C (the calibration of physics.md §5.9, from the settling run).
struct Settled {
  double v = 0;      ///< mean settling velocity over the last quarter, m/s
  double drift = 0;  ///< relative change between the last two eighths
  double wall_s = 0;
  double sigma = 0;  ///< kernel width, m
};

Settled settle(int n, double dx, double d, int passes, double tau, bool correction, long steps) {
  const double L = n * dx, c = 0.5 * L + 0.3 * dx;  // off the node, in no symmetric position
  const double dt = (tau - 0.5) * dx * dx / (3 * kNu);
  Coupled cc = Coupled::from_text(box_deck(
      n, dx,
      fmt::format(R"(
[fluid]
tau = {tau}
[particles]
diameter = {d:.17g}
density = 2600.0
gravity = [0.0, 0.0, -9.81]
[particles.time_step]
dt = {dtp:.17g}
allow_unsafe = true
[particles.init]
mode = "list"
positions = [{c:.17g}, {c:.17g}, {c:.17g}]
[coupling]
mode = "two_way"
kernel = "peskin4"
filter_passes = {p}
buoyancy = true
hold_suspension = true
self_correction = "{sc}"
)",
                  fmt::arg("tau", tau), fmt::arg("d", d), fmt::arg("dtp", dt / 4), fmt::arg("c", c),
                  fmt::arg("p", passes), fmt::arg("sc", correction ? "on" : "off"))));
  cc.initialize();
  Settled r;
  r.sigma = filter_sigma(Kernel::kPeskin4, passes) * dx;
  double w[2] = {0, 0};  // sums over the last two eighths
  for (long k = 0; k < steps; ++k) {
    cc.run(1);
    const double v = -cc.store().vz[0];
    if (k >= steps * 3 / 4) r.v += v / double(steps - steps * 3 / 4);
    if (k >= steps * 6 / 8 && k < steps * 7 / 8) w[0] += v;
    if (k >= steps * 7 / 8) w[1] += v;
  }
  r.drift = std::abs(w[1] - w[0]) / std::abs(w[0]);
  r.wall_s = cc.wall_s;
  return r;
}

TEST(TwoWayValidation, StokesSettlingSelfCorrection) {
  Threads one(1);
  // d_p = dx·(d/dx); σ ≥ d_p in every row (Peskin-4 alone has σ = 0.724 dx; each filter pass adds
  // dx²/2 to σ²). τ = 2 (ν = ½ in lattice units) makes the viscous times short: the particle's
  // own disturbance develops over σ²/ν ≈ 1–8 steps, the periodic flow over L²/(4π²ν) = 29–52
  // steps (its slowest mode; L²/ν itself is 1150–2050 steps); 400 steps are ≥ 7.5 of those, and
  // the last quarter is averaged (its two halves agree to < 1e-3, asserted). L/σ ≥ 16: the
  // regularised point force sees Hasimoto's periodic sum (C_calibrated at dx/d_p = 0.5 from
  // L = 32 and 48 dx agrees to 0.3 %, i.e. 0.1 % in v); a/L ≤ 1/32 keeps the (a/L)³ term ≤ 1e-4.
  struct Row {
    double dx_over_d;
    int n, passes;
  };
  const double dx = 10e-6, tau = 2.0;
  const long steps = 400;
  const double C_default = 0.02994;
  for (const Row& row : {Row{2.0, 24, 0}, Row{1.0, 32, 1}, Row{0.5, 32, 7}}) {
    const double d = dx / row.dx_over_d, L = row.n * dx, aL = 0.5 * d / L;
    const double Ut = (2600 - kRhoF) * kG * d * d / (18 * kMu);
    const double H = 1 - 2.837 * aL + 4.19 * aL * aL * aL;
    const Settled on = settle(row.n, dx, d, row.passes, tau, true, steps);
    const Settled off = settle(row.n, dx, d, row.passes, tau, false, steps);
    const double err_on = on.v / (Ut * H) - 1, err_off = off.v / (Ut * H) - 1;
    const double C_cal = (off.v / Ut - H) * on.sigma / (3 * kPi * d);
    print_validation(
        fmt::format("two_way_stokes_settling_dx_d{:g}", row.dx_over_d), std::abs(err_on), on.wall_s,
        fmt::format(
            "uncorrected_error={:.4g} uncorrected_wall_s={:.3g} sigma_d={:.3f} L_d={:g} "
            "a_L={:.4g} hasimoto={:.5f} C_default={} C_calibrated={:.5f} steps={} drift={:.2g} "
            "signed_error={:.4g}",
            err_off, off.wall_s, on.sigma / d, L / d, aL, H, C_default, C_cal, steps,
            std::max(on.drift, off.drift), err_on));
    // 5 %: physics.md §6 for two-way settling with the §5.9 correction; the default C differs
    // from the calibrated one by ≤ 6 %, i.e. ≤ 0.06 K M ≈ 1.5 % in v here
    EXPECT_LE(std::abs(err_on), 0.05);
    // without the correction the particle must be clearly too fast (K M ≈ 0.2–0.3 at σ ≈ d_p):
    // the case distinguishes a working correction from none
    EXPECT_GE(err_off, 0.10);
    EXPECT_LE(on.drift, 1e-3);
    EXPECT_LE(off.drift, 1e-3);
  }
}

// ------------------------------------------------------------------ 4. hindered settling

/// F_total(ε, Re_p) = F_A/ε per 3πμd_pU_s (F_A the model-A drag), typed here from the published
/// forms (physics.md §5.4, the table's "F (as published)" and "model-A drag" columns), not taken
/// from the code's total_force_factor: Stokes without a voidage function, K = 3πμd, F_total =
/// ε⁻²; Di Felice 1994, F_A = ½C_d ρ_f (πd²/4) ε^(2−χ)|w|w, C_d = (0.63 + 4.8/√Re)², χ = 3.7 −
/// 0.65 exp(−½(1.5 − log₁₀Re)²), i.e. F_total = C_d Re ε^(−1−χ)/24; Beetstra 2007 (F the drag
/// without the mean-pressure part, F_total = F/ε); Tenneti 2011 (F the total force, as is).
/// Checked below against the tabulated values of tests/unit/coupling/test_drag.cpp.
double published_total_force(const std::string& drag, double eps, double re) {
  const double phi = 1 - eps, e2 = eps * eps, e3 = e2 * eps;
  if (drag == "stokes") return 1 / e2;
  if (drag == "di_felice") {
    const double l = 1.5 - std::log10(re);
    const double chi = 3.7 - 0.65 * std::exp(-0.5 * l * l);
    const double cd_re = std::pow(0.63 * std::sqrt(re) + 4.8, 2);  // C_d Re
    return cd_re / 24 * std::pow(eps, -1 - chi);
  }
  if (drag == "beetstra") {
    const double F = 10 * phi / e2 + e2 * (1 + 1.5 * std::sqrt(phi)) +
                     0.413 * re / (24 * e2) *
                         (1 / eps + 3 * phi * eps + 8.4 * std::pow(re, -0.343)) /
                         (1 + std::pow(10.0, 3 * phi) * std::pow(re, -(1 + 4 * phi) / 2));
    return F / eps;
  }
  if (drag == "tenneti")
    return (1 + 0.15 * std::pow(re, 0.687)) / e3 + 5.81 * phi / e3 +
           0.48 * std::cbrt(phi) / (e3 * eps) +
           phi * phi * phi * re * (0.95 + 0.61 * phi * phi * phi / e2);
  ADD_FAILURE() << "no published form typed for " << drag;
  return 0;
}

TEST(TwoWayValidation, PublishedTotalForceMatchesTheTabulatedValues) {
  // tests/unit/coupling/test_drag.cpp's values (Python from the papers' formulas, 17 digits).
  const struct {
    const char* drag;
    double eps, re, want;
  } rows[] = {
      {"di_felice", 0.9, 0.01, 1.6165622833749853},  {"di_felice", 0.6, 1.0, 12.169202195025878},
      {"di_felice", 0.4, 100.0, 225.15687912761385}, {"beetstra", 0.9, 0.01, 2.698844213660845},
      {"beetstra", 0.6, 1.0, 19.738731992864945},    {"beetstra", 0.4, 100.0, 224.47353843089616},
      {"tenneti", 0.9, 0.01, 2.517007358934612},     {"tenneti", 0.6, 1.0, 18.87998599899288},
      {"tenneti", 0.5, 100.0, 81.41415640938699}};
  for (const auto& r : rows)
    EXPECT_NEAR(published_total_force(r.drag, r.eps, r.re), r.want, 1e-12 * r.want)
        << r.drag << " eps " << r.eps << " Re " << r.re;
}

/// Homogeneous suspension settling at zero net volume flux, model A (physics.md §3.1, §6): per
/// particle F_d − V_p ∇p̄ + (ρ_p − ρ_f)V_p g = 0 and for the fluid −ε∇p̄ − n F_d = 0 (mean
/// pressure gradient ∇p̄ holding the suspension, the hydrostatic part taken out by buoyancy)
/// give F_d/ε = F_total = (ρ_p − ρ_f)V_p g: the closure's total force balances the net weight.
/// With F_d = K_p w, K_p = 3πμd ε² F_total(ε, Re_p), w the interstitial slip, and the settling
/// velocity in the zero-volume-flux frame v = ε w (= U_s, the superficial slip):
///   v = U_t / F_total(φ_s),  U_t = (ρ_p − ρ_f) g d²/(18μ).
/// Our Stokes closure has no voidage function (K = 3πμd, F_total = ε⁻²): v = U_t ε² in model A.
/// The box keeps zero net momentum (hold_suspension), not zero volume flux; the slip does not
/// depend on the frame, so the test measures v = v_p − j with j = φ v_p + ⟨u_s⟩ the mixture's
/// volume flux (v_p − j = ε(v_p − ⟨u_s⟩/ε) = ε w exactly).
/// Homogeneity: spacing 2 dx with bare Peskin-4 deposits exactly uniformly (see
/// lattice_suspension), so the kernel-interpolated ε at every particle is the box's 1 − φ, every
/// particle settles alike and the resolved stress is zero. The self-induced correction is off:
/// with a uniform deposit the interpolated velocity is the phase-averaged interstitial velocity
/// the closure is defined with (each particle's disturbance is part of the uniform mean).
struct Hindered {
  double v = 0, phi = 0, eps = 0, re = 0, Ut = 0, d = 0, wall_s = 0, drift = 0;
};

Hindered hindered(double phi_target, const std::string& drag, long steps) {
  const int n = 8;
  const double dx = 10e-6;
  Coupled c = Coupled::from_text(
      lattice_suspension(n, dx, phi_target, drag, 1.0, "self_correction = \"off\""));
  c.initialize();
  Hindered h;
  const auto& p = c.store();
  double vol = 0;
  for (std::size_t i = 0; i < p.size(); ++i) vol += sphere_volume(p.r[i]);
  h.phi = vol / std::pow(n * dx, 3);
  h.eps = 1 - h.phi;
  h.d = 2 * p.r[0];
  h.Ut = (2600 - kRhoF) * kG * h.d * h.d / (18 * kMu);
  const Units un(c.fluid().grid());
  std::vector<double> rho, u;
  auto measure = [&] {
    c.fluid().fields(rho, u);
    double us = 0, vp = 0;
    for (std::size_t b = 0; b < rho.size(); ++b) us += u[3 * b + 2];
    us *= un.velocity / double(rho.size());
    for (std::size_t i = 0; i < p.size(); ++i) vp += p.vz[i];
    vp /= double(p.size());
    return -(vp - (h.phi * vp + us));  // along g: v_p − j
  };
  double w[2] = {0, 0};
  for (long k = 0; k < steps; ++k) {
    c.run(1);
    if (k >= steps / 2) w[k >= steps * 3 / 4] += measure();
  }
  h.v = (w[0] + w[1]) / double(steps - steps / 2);
  h.drift = std::abs(w[1] - w[0]) / std::abs(w[0]);
  h.re = kRhoF * h.d * h.v / kMu;  // ρ_f d ε|w|/μ, the closures' Re_p
  h.wall_s = c.wall_s;
  return h;
}

TEST(TwoWayValidation, HinderedSettlingConvention) {
  // 4³ particles in 8³ nodes (dx = 10 µm, τ = 1), ρ_p = 2600, d = 0.91–1.66 dx for φ_s =
  // 0.05–0.3, Re_p < 0.003. Transients: the particles relax in m/K ≤ 2.4 fluid steps and the
  // uniform fluid follows through the exchange; 300 steps, the last half averaged (its quarters
  // agree to < 1e-4, asserted). The expected F_total is the published closure typed in this
  // file (published_total_force), evaluated at the measured Re_p. Tolerance 1e-9: the state is
  // exactly uniform, so what is left is round-off (measured ≤ 2.1e-15) and the weak
  // compressibility (δρ ≈ 0 here); the old 2 %, against the code's own total_force_factor, let
  // any convention error of that code through (a factor ε, or a 1 % coefficient).
  Threads one(1);
  struct RowOut {
    std::string name;
    double err;
  };
  std::vector<RowOut> rows;
  for (const char* drag : {"stokes", "beetstra", "tenneti", "di_felice"}) {
    for (double phi : {0.05, 0.1, 0.2, 0.3}) {
      const Hindered h = hindered(phi, drag, 300);
      const double F = published_total_force(drag, h.eps, h.re);
      const double err = h.v * F / h.Ut - 1;
      const std::string name = fmt::format("two_way_hindered_{}_phi{:g}", drag, phi);
      print_validation(name, std::abs(err), h.wall_s,
                       fmt::format("v_Ut={:.6f} closure_Ut_over_F={:.6f} eps={:.4f} re_p={:.3g} "
                                   "drift={:.2g}",
                                   h.v / h.Ut, 1 / F, h.eps, h.re, h.drift));
      EXPECT_LE(h.drift, 1e-4) << name;
      rows.push_back({name, err});
    }
  }
  // (hold_suspension once put the particles' whole net weight on the fluid only, which
  // settled every row at U_t/(ε F_total); now the gradient acts on both phases.)
  for (const RowOut& r : rows) EXPECT_LE(std::abs(r.err), 1e-9) << r.name;
}

// ------------------------------------------------------------------ 5./6. fixed beds

/// A fixed bed of frozen spheres in a periodic cube, driven by fluid.body_force B, which stands
/// for the pressure gradient −dp/dx = B (model A: the fluid receives ε ρ B per node, each frozen
/// particle V_p B, and the bed holds both). In the steady state the fluid's drive balances the
/// drag, ε̄ B V = N K u_int, so the pressure drop per length is the mean applied drive per volume,
///   Δp/L = (Σ_b ρ_b ε_b ΔV + Σ_p V_p) B / V   (= B up to δρ),
/// and the closure's own fixed-bed limit, with K = 3πμd ε² F_total and u_int = U_s/ε, is
///   Δp/L = n K U_s/ε² = 18 μ φ_s F_total(ε, Re_p) U_s / d²,   Re_p = ρ_f d U_s/μ,
/// e.g. Beetstra (F_total = F_BVK/ε): 18μφ_sU_s/d² [10φ_s/ε³ + ε(1 + 1.5√φ_s) + O(Re_p)], whose
/// first term is Carman–Kozeny, 180μφ_s²U_s/(ε³d²); Ergun, 150μφ_s²U_s/(ε³d²) +
/// 1.75ρ_fφ_sU_s²/(ε³d), is reported beside (a correlation of real beds, not the closure).
struct Bed {
  double dpdx = 0, closure = 0, ergun = 0, ck = 0, us = 0, eps = 0, re = 0, wall_s = 0;
  double change = 0;           ///< relative change of U_s over the last 10 % of the steps
  double eps_spread = 0;       ///< (max − min)/mean of ε over the nodes
  double coupling_number = 0;  ///< max βΔt/(ρ_f ε) (coupling results)
  long steps = 0, clamps = 0;
  bool finite = true;
};

/// m³ spheres of diameter d on a simple-cubic lattice of spacing ell (jitter: each centre moved
/// by up to ±jitter·dx per axis, deterministic), resolution dx = ell/cells_per_ell.
Bed fixed_bed(double phi, int cells_per_ell, int passes, const std::string& drag, double tau,
              double body_force, long steps, double jitter = 0) {
  const int m = 4;
  const double d = 10e-6, ell = d * std::cbrt(kPi / (6 * phi)), dx = ell / cells_per_ell;
  const int n = m * cells_per_ell;
  const double dt = (tau - 0.5) * dx * dx / (3 * kNu);
  std::string init = lattice_list(m, ell, true);
  if (jitter > 0) {
    std::string pos;
    unsigned long long state = 12345;
    auto uni = [&state] {  // LCG (Knuth MMIX), uniform in [−1, 1)
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return double(state >> 11) / double(1ULL << 53) * 2 - 1;
    };
    for (int k = 0; k < m; ++k)
      for (int j = 0; j < m; ++j)
        for (int i = 0; i < m; ++i) {
          const double x[3] = {(i + 0.5) * ell, (j + 0.5) * ell, (k + 0.5) * ell};
          for (int a = 0; a < 3; ++a)
            pos += fmt::format("{}{:.17g}", pos.empty() ? "" : ", ", x[a] + jitter * dx * uni());
        }
    std::string motion;
    for (int q = 0; q < m * m * m; ++q) motion += fmt::format("{}\"frozen\"", q ? ", " : "");
    init = fmt::format("mode = \"list\"\nallow_overlap = true\npositions = [{}]\nmotion = [{}]\n",
                       pos, motion);
  }
  Coupled c = Coupled::from_text(
      box_deck(n, dx,
               fmt::format(R"(
[fluid]
tau = {tau}
body_force = [{B:.17g}, 0.0, 0.0]
[particles]
diameter = {d:.17g}
density = 2600.0
[particles.time_step]
dt = {dt:.17g}
allow_unsafe = true
[particles.init]
{init}
[coupling]
mode = "two_way"
drag = "{drag}"
kernel = "peskin4"
filter_passes = {p}
self_correction = "off"
)",
                           fmt::arg("tau", tau), fmt::arg("B", body_force), fmt::arg("d", d),
                           fmt::arg("dt", dt), fmt::arg("init", init), fmt::arg("drag", drag),
                           fmt::arg("p", passes))));
  c.initialize();
  const fluid::GridView g = c.fluid().grid();
  const Units un(g);
  std::vector<double> rho, u;
  auto superficial = [&] {
    c.fluid().fields(rho, u);
    double us = 0;
    for (std::size_t b = 0; b < rho.size(); ++b) us += u[3 * b];
    return us / double(rho.size()) * un.velocity;
  };
  Bed r;
  double us_ref = 0;
  for (long k = 0; k < steps; ++k) {
    c.run(1);
    if (k == steps - steps / 10 - 1) us_ref = superficial();
  }
  r.steps = c.steps_done;
  r.us = superficial();
  r.change = std::abs(r.us - us_ref) / std::abs(r.us);
  const fluid::ExchangeFields& ex = *c.fluid().exchange();
  double rho_eps = 0, emin = 1, emax = 0, emean = 0;
  for (std::size_t b = 0; b < rho.size(); ++b) {
    rho_eps += rho[b] * ex.eps[b];
    emin = std::min(emin, ex.eps[b]);
    emax = std::max(emax, ex.eps[b]);
    emean += ex.eps[b] / double(rho.size());
    for (int a = 0; a < 3; ++a) r.finite = r.finite && std::isfinite(u[3 * b + a]);
    r.finite = r.finite && std::isfinite(rho[b]);
  }
  r.eps_spread = (emax - emin) / emean;
  const auto& p = c.store();
  double vol = 0;
  for (std::size_t i = 0; i < p.size(); ++i) vol += sphere_volume(p.r[i]);
  const double V = std::pow(n * dx, 3), dV = dx * dx * dx;
  const double phi_b = vol / V;
  r.eps = 1 - phi_b;
  r.dpdx = (rho_eps * dV + vol) * body_force / V;
  r.re = kRhoF * d * r.us / kMu;
  const double e3 = r.eps * r.eps * r.eps;
  r.closure = 18 * kMu * phi_b * published_total_force(drag, r.eps, r.re) * r.us / (d * d);
  r.ergun = 150 * kMu * phi_b * phi_b * r.us / (e3 * d * d) +
            1.75 * kRhoF * phi_b * r.us * r.us / (e3 * d);
  r.ck = 180 * kMu * phi_b * phi_b * r.us / (e3 * d * d);
  r.clamps = long(c.results()["coupling_clamps"]);
  r.coupling_number = c.results()["coupling_number_max"];
  r.wall_s = c.wall_s;
  return r;
}

TEST(TwoWayValidation, FixedBedPressureDrop) {
  // Beetstra (the two-way default). Resolution series at ε = 0.6 (φ_s = 0.4, lattice spacing
  // ell = 1.094 d): dx = ell/k, k = 1…4, i.e. dx/d_p = 1.09, 0.55, 0.36, 0.27, with the kernel
  // widened by filter passes so that ε is homogeneous (k = 1, 2: exactly, Peskin-4's unit and
  // even/odd partitions of unity; k = 3, 4: the lattice mode of the deposit is damped by
  // cos²(π/k) per pass, leaving a spread of ε of ~1 %). Then ε = 0.5 and 0.4 (overlapping frozen
  // spheres at ε = 0.4: the unresolved model only sees volumes) at k = 2. B = 10⁵ N/m³ gives U_s ≈
  // 10–70 µm/s, Re_p < 1e-3. The bed relaxes at its drag rate β/ρ_f ≫ 1/Δt (semi-implicit drag), so
  // 200 steps are steady (U_s changes < 1e-9 over the last 20, asserted). The closure is
  // Beetstra as published, typed in this file (published_total_force), not the code's own
  // total_force_factor. Tolerances from the analysis: exactly uniform rows (k = 1, 2, no
  // passes: ε spread ≤ 6e-16) leave round-off and the weak compressibility, measured ≤ 2.7e-15:
  // 1e-9; the filtered rows (k = 3, 4) keep a residual ε non-uniformity whose effect is second
  // order in its spread (0.6 % and 1.1 %: measured 8.3e-6 and 3.2e-5, ≈ 0.25 s²): 1e-4. The old
  // 2 % let a 1 % convention error of the code through. Self-correction off: in a homogeneous
  // bed the interpolated velocity already is the mean interstitial velocity the closure wants.
  Threads one(1);
  struct Row {
    double phi;
    int k, passes;
  };
  for (const Row& row : {Row{0.4, 1, 0}, Row{0.4, 2, 0}, Row{0.4, 3, 4}, Row{0.4, 4, 8},
                         Row{0.5, 2, 0}, Row{0.6, 2, 0}}) {
    const Bed b = fixed_bed(row.phi, row.k, row.passes, "beetstra", 1.0, 1e5, 200);
    const double err = b.dpdx / b.closure - 1;
    const double d_over_dx = row.k / std::cbrt(kPi / (6 * row.phi));
    print_validation(
        fmt::format("two_way_fixed_bed_beetstra_eps{:g}_dx_d{:.3g}", 1 - row.phi, 1 / d_over_dx),
        std::abs(err), b.wall_s,
        fmt::format("dpdx={:.6g} closure={:.6g} ergun_dev={:.4f} carman_kozeny_dev={:.4f} "
                    "U_s={:.4g} re_p={:.2g} eps_spread={:.2g} passes={} steps={} change={:.2g}",
                    b.dpdx, b.closure, b.dpdx / b.ergun - 1, b.dpdx / b.ck - 1, b.us, b.re,
                    b.eps_spread, row.passes, b.steps, b.change));
    EXPECT_LE(std::abs(err), row.passes == 0 ? 1e-9 : 1e-4);
    EXPECT_LE(b.change, 1e-9);
    EXPECT_EQ(b.clamps, 0);
  }
}

TEST(TwoWayValidation, StiffBedStable) {
  // ε = 0.36 (φ_s = 0.64, overlapping frozen spheres), TRT at τ = 0.51 (ν = 1/300 in lattice
  // units, τ⁻ = 19.25 at Λ = 3/16), Beetstra (F_total ≈ 138, coupling number βΔt/(ρε) ≈ 0.5):
  // 4³ spheres jittered by up to ±0.15 dx about a lattice of spacing 2 dx and 4 filter passes,
  // so that ε varies in space (by ~10 %; bare Peskin-4 on the lattice would make it uniform)
  // and the resolved flow has something to do. 10⁴ fluid steps, the watchdog every 100 (NaN,
  // |ρ − 1| > 0.1, Mach; coupling fields finite), finite fields at the end. The pressure drop is
  // compared with the closure at the mean ε: where ε varies, the drag (≈ ε^−4.6 here) varies by
  // ~40 % from node to node and the flow takes the more open paths, lowering Δp/L by an amount
  // second order in the spread s of ε (≈ −0.7 s² from jitter/passes scans, −1 % here); 3 %
  // ("within a few %") leaves room for that and fails on any first-order error.
  Threads one(1);
  const Bed b = fixed_bed(0.64, 2, 4, "beetstra", 0.51, 1e5, 10000, 0.15);
  const double err = b.dpdx / b.closure - 1;
  print_validation("two_way_stiff_bed_eps0.36_tau0.51", std::abs(err), b.wall_s,
                   fmt::format("steps={} dpdx={:.6g} closure={:.6g} ergun_dev={:.4f} "
                               "eps_spread={:.3g} U_s={:.4g} change={:.2g} clamps={} "
                               "coupling_number={:.3g}",
                               b.steps, b.dpdx, b.closure, b.dpdx / b.ergun - 1, b.eps_spread, b.us,
                               b.change, b.clamps, b.coupling_number));
  EXPECT_EQ(b.steps, 10000);
  EXPECT_TRUE(b.finite);
  EXPECT_LE(std::abs(err), 0.03);
}

}  // namespace
}  // namespace lbdem::coupling::testing
