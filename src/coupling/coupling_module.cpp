// The coupling module (physics.md §5): sees the fluid through fluid::FluidPort and the particles
// through the DEM's external-force hook and particle store. Per fluid step (§5.1):
//   pre_step: node fields of the frozen fluid (interstitial u, ε, ∇·σ + ρ_f G), filtered with
//             the adjoint of the deposit filter; clear the particles' drag accumulators;
//   DEM sub-steps: drag K(u − v) integrated exactly by the DEM kicks, stress forces, buoyancy;
//   step (two-way): ε and the reaction, spread with the same weights, into the fluid's
//             exchange fields (semi-implicit or explicit, §5.8).
#include "lbdem/coupling/coupling_module.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "lbdem/core/error.hpp"
#include "lbdem/core/stop.hpp"
#include "lbdem/coupling/kernels/drag.hpp"
#include "lbdem/coupling/kernels/filter.hpp"
#include "lbdem/coupling/kernels/interpolation.hpp"
#include "lbdem/coupling/kernels/paper_groups.hpp"
#include "lbdem/coupling/kernels/stress.hpp"
#include "lbdem/dem/particle_module.hpp"
#include "lbdem/fluid/fluid_port.hpp"
#include "lbdem/io/state.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/geometry.hpp"

namespace lbdem::coupling {
namespace {

constexpr double kCs2 = 1.0 / 3.0;

/// Adds the wall time of its scope to a counter (the coupling's share of the step).
class ScopeTimer {
 public:
  explicit ScopeTimer(double& acc) : acc_(acc), t0_(std::chrono::steady_clock::now()) {}
  ~ScopeTimer() {
    acc_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  ScopeTimer(const ScopeTimer&) = delete;
  ScopeTimer& operator=(const ScopeTimer&) = delete;

 private:
  double& acc_;
  std::chrono::steady_clock::time_point t0_;
};
/// Node fields the particles interpolate: interstitial u (m/s), ε, stress force density (N/m³).
constexpr int kComps = 7;

struct Config {
  bool two_way = false;
  std::string fluid_field = "steady";
  double steady_tol = 1e-7;
  long steady_max = 200000;
  Kernel kernel = Kernel::kPeskin4;
  int passes = 0;
  DragClosure drag = DragClosure::kStokes;
  bool stress = true, buoyancy = false, hold = false, explicit_exchange = false;
  double eps_min = 0.3;
  bool self_correction = false;
  bool drag_per_fluid_step = false;  ///< coupling.drag_update = "fluid_step"
  double mobility_factor = 0.02994;
  std::string reference = "none";
  bool start_with_fluid = false;
};

class CouplingModule;

/// The DEM's view of the fluid: per particle slot, the fields interpolated at the start of the
/// fluid step (cached; re-interpolated after a neighbour rebuild reorders the slots).
class FluidForce final : public dem::ExternalForce {
 public:
  explicit FluidForce(CouplingModule* m) : m_(m) {}
  void add(const dem::ParticleStore& p, Real time, dem::ForceArrays f) override;
  bool has_drag() const override { return true; }
  void drag(const dem::ParticleStore& p, Real time, dem::DragArrays d) override;
  bool add_unchanged(const dem::ParticleStore& p) const override;
  bool drag_unchanged(const dem::ParticleStore& p) const override;

 private:
  CouplingModule* m_;
};

class CouplingModule final : public scene::Module {
 public:
  CouplingModule(const scene::Deck& d, const scene::Geometry& g) : geom_(g) { read(d); }

  std::string name() const override { return "coupling"; }
  scene::Role role() const override { return scene::Role::kCoupling; }

  void connect(const std::vector<scene::Module*>& all) override {
    for (scene::Module* m : all) {
      if (auto* f = dynamic_cast<fluid::FluidPort*>(m)) port_ = f;
      if (auto* p = dynamic_cast<dem::ParticleModule*>(m)) pm_ = p;
    }
    if (!port_ || !pm_) throw std::logic_error("coupling: fluid or particle module missing");
    force_ = std::make_shared<FluidForce>(this);
    pm_->set_external_force(force_);
    if (c_.two_way) port_->request_exchange();
    pm_->add_frame_field([this](const dem::ParticleStore& p, std::string& name, int& comps,
                                std::vector<double>& v) { fluid_force_field(p, name, comps, v); });
    const fluid::GridView g = port_->grid();
    dx_ = g.dx;
    dt_ = g.dt;
    rho_f_ = g.rho_f;
    mu_ = g.mu;
    // The injector's inlet flow: the velocity a particle at x would see (first used at the first
    // loop step, after initialize(); `check` gets the developed profile).
    pm_->set_inlet_flow([this](const double x[3], double u[3]) { point_velocity(x, u); });
    if (sigma_width_ > 0) {
      const double v0 = filter_sigma(c_.kernel, 0);
      const double need = sigma_width_ * sigma_width_ / (dx_ * dx_) - v0 * v0;
      const double passes = need > 0 ? std::ceil(2 * need - 1e-9) : 0;
      // The same limit as coupling.filter_passes: σ² = v0² + passes·Δx²/2.
      constexpr double kMaxPasses = 64;
      if (!(passes <= kMaxPasses))
        throw DeckError("coupling.filter_width", sigma_where_,
                        fmt::format("{:g} m needs {:.6g} filter passes at Δx = {:g} m; the limit "
                                    "is {:g} passes (filter_width ≤ {:.6g} m)",
                                    sigma_width_, passes, dx_, kMaxPasses,
                                    dx_ * std::sqrt(v0 * v0 + kMaxPasses / 2)));
      c_.passes = static_cast<int>(passes);
    }
    choose_interval();
  }

  void initialize() override;
  double dt() const override { return dt_; }
  long loop_interval() const override { return interval_; }
  void set_dt(double) override {}
  void pre_step() override;
  void step() override;
  void post_step() override;
  std::vector<std::string> write_frame(const std::filesystem::path&, long) override { return {}; }
  void series(scene::NamedValues& out) const override;
  void report(Report& r) const override;
  void report_paper_groups(Report& r, double U_max, double d) const;
  void check_health(long step) const override;
  void results(scene::NamedValues& out) const override;
  double memory_bytes() const override {
    const double nbox = double(geom_.cells[0]) * geom_.cells[1] * geom_.cells[2];
    // fields + scratch, deposit, the fluid's interval sums
    return nbox * 8 * (kComps * 2 + (c_.two_way ? 5 : 0) + (interval_sums() ? 3 : 0));
  }
  std::string progress_note() const override {
    return c_.two_way ? fmt::format("ε_min={:.3f}", eps_min_seen_) : std::string{};
  }
  void save(io::State& s) const override;
  void load(const io::State& s) override;

  // --- used by FluidForce
  void refresh_cache(const dem::ParticleStore& p);
  struct Cached {
    double u[3], eps;
    double fr[3];  ///< N, resolved stress force V_p ∇·σ (the fluid feels it back)
    double M;      ///< s/kg, self-mobility (screened by the surrounding particles), §5.9
    // The closure's K at slip s_ref, valid while |slip − s_ref| ≤ band: K changes by less than
    // kDragTolerance relative there (frozen: band = ∞; Stokes: ∞). −1: not evaluated yet.
    double K, s_ref, band;
  };
  /// Relative change of K_p below which the closure is not evaluated again within a fluid step.
  static constexpr double kDragTolerance = 1e-6;
  std::vector<Cached>& cache() { return cache_; }
  /// K_p for a particle of diameter d at `slip`, from its cached entry (re-evaluated when the
  /// slip leaves the band where K changes by less than kDragTolerance; with drag_update =
  /// "fluid_step" the first evaluation of the fluid step is held: an infinite band).
  double cached_K(Cached& c, double d, double slip) const {
    if (c.K >= 0 && std::abs(slip - c.s_ref) <= c.band) return c.K;
    c.K = closure_K(d, c.eps, slip, c.M);
    c.s_ref = slip;
    if (c_.drag_per_fluid_step) {  // held until the cache is refreshed (next fluid step)
      c.band = std::numeric_limits<double>::infinity();
      return c.K;
    }
    const double h = std::max(
        1e-3 * slip, 1e-9 * (std::abs(c.u[0]) + std::abs(c.u[1]) + std::abs(c.u[2])) + 1e-300);
    const double dK = std::abs(closure_K(d, c.eps, slip + h, c.M) - c.K) / h;
    c.band = dK > 0 ? 0.5 * kDragTolerance * c.K / dK : std::numeric_limits<double>::infinity();
    return c.K;
  }
  bool cache_valid(const dem::ParticleStore& p) const {
    return cache_ok_ && cache_.size() == p.size() && cache_rebuilds_ == solver().rebuilds();
  }
  /// K_p of the closure, with the self-induced velocity correction K/(1 − K M) when on
  /// (physics.md §5.9); M is the particle's screened self-mobility (Cached::M).
  double closure_K(double d, double eps, double slip, double M) const {
    const DragInput in{mu_, rho_f_, d, eps, slip};
    double K = drag_coefficient(c_.drag, in);
    if (c_.self_correction) {
      const double KM = K * M;
      K = KM < 0.9 ? K / (1 - KM) : K * 10;  // capped; report() warns when σ is too narrow
    }
    return K;
  }
  bool ready() const { return ready_; }
  // Which fluid step the hooks last wrote in (the DEM keeps their arrays within one step when
  // nothing they read has changed): epoch_ advances every fluid step.
  long epoch_ = 0, add_epoch_ = -1, drag_epoch_ = -1;
  long add_rebuilds_ = -1, drag_rebuilds_ = -1;  ///< slot order of the arrays they wrote
  bool drag_static_ = false;  ///< the last drag() gave every particle a K independent of v
  double& hook_seconds() { return wall_hooks_; }
  const dem::DemSolver& solver() const { return pm_->solver(); }

 private:
  void read(const scene::Deck& d);
  void node_fields();
  void develop();
  void exchange();
  /// Semi-implicit exchange: give each free particle its share of the implicit term's momentum
  /// defect (exact total momentum over a run); `back` += their sum (N).
  /// `usum`: an interval's velocity sums (ExchangeFields::usum over interval_ collisions), or
  /// null for one fluid step (u_new_, the velocity of the next collision).
  void return_defect(const fluid::GridView& g, const Grid& gv, const std::vector<Stencil>& st,
                     double cK, double cFsi, const std::vector<double>* usum, double back[3]);
  /// A coupling interval over a live fluid, semi-implicit: return the implicit term's momentum
  /// of the interval just stepped (its collisions' velocity sums) to the particles, and close
  /// the interval's momentum balance (defect_, particle_force_). Called by post_step, after the
  /// fluid's steps of the interval (checkpoints and output see the balance closed).
  void settle_interval();
  /// The momentum balance of a loop step: the fluid's force summed over the wet nodes
  /// (node(b, row, f[3]) gives a node's, N) per row in parallel and added in row order (the
  /// same bits for any thread count), against the particles' force pf + back; sets
  /// particle_force_ and defect_ (N: round-off, but for the share of frozen or driven
  /// particles, held by a constraint that takes momentum anyway).
  template <class NodeForce>
  void close_balance(const fluid::GridView& g, const double pf[3], const double back[3],
                     NodeForce&& node) {
    const Index nx = g.n[0], rows = Index(g.n[1]) * g.n[2];
    std::vector<std::array<double, 3>> part(std::size_t(rows), {0, 0, 0});
#pragma omp parallel for schedule(static)
    for (Index r = 0; r < rows; ++r) {
      std::array<double, 3> sum{0, 0, 0};
      for (Index b = r * nx; b < (r + 1) * nx; ++b) {
        if (!g.fluid[b]) continue;
        double f[3];
        node(b, r, f);
        for (int a = 0; a < 3; ++a) sum[a] += f[a];
      }
      part[std::size_t(r)] = sum;
    }
    double ff[3] = {0, 0, 0};
    for (const auto& v : part)
      for (int a = 0; a < 3; ++a) ff[a] += v[a];
    double num = 0;
    for (int a = 0; a < 3; ++a) {
      particle_force_[a] = pf[a] + back[a];
      num += (ff[a] + pf[a] + back[a]) * (ff[a] + pf[a] + back[a]);
    }
    defect_ = std::sqrt(num);
  }
  /// Lattice conversions of the exchange over one loop step (interval_ fluid steps).
  struct ExchangeUnits {
    double cK, cF, cFsi, inv_T;
  };
  ExchangeUnits exchange_units() const {
    const double dV = dx_ * dx_ * dx_;
    const double cF = dt_ * dt_ / (rho_f_ * dx_ * dx_ * dx_ * dx_);  // N → lattice force
    return {dt_ / (rho_f_ * dV), cF, 1.0 / cF, 1.0 / (dt_ * double(interval_))};
  }
  void reference_results(scene::NamedValues& out) const;
  /// Set the particles' body acceleration: particles.gravity plus the coupling's share of the
  /// fluid's drive V_p ρ_f G/m (model A: it stands for a pressure gradient), buoyancy
  /// −(ρ_f/ρ_p) g and the hold_suspension gradient; none of these is spread back.
  void update_particle_acceleration();
  /// The kernel weights of every particle at its current position, computed once (in
  /// parallel) and reused until a particle step moves or reorders them: the exchange at the
  /// end of a fluid step and the interpolation at the start of the next share them.
  const std::vector<Stencil>& stencils(const dem::ParticleStore& p);
  double screened_mobility(double d, double vp, double eps) const;
  void fluid_force_field(const dem::ParticleStore& p, std::string& name, int& comps,
                         std::vector<double>& v);
  /// Fluid velocity (m/s) at a point x (m), interpolated as for a particle (analytic field, or
  /// before initialize(): the developed profile of the drive).
  void point_velocity(const double x[3], double u[3]) const {
    const double xi[3] = {(x[0] - geom_.lo[0]) / dx_, (x[1] - geom_.lo[1]) / dx_,
                          geom_.dimension == 3 ? (x[2] - geom_.lo[2]) / dx_ : 0.5};
    u[0] = u[1] = u[2] = 0;
    if (c_.fluid_field == "analytic" || !ready_) {
      if (port_->analytic_velocity(xi, u))
        for (int a = 0; a < 3; ++a) u[a] *= dx_ / dt_;
    } else {
      Stencil s;
      make_stencil(grid_view(), c_.kernel, xi, s);
      for (int k = 0; k < s.count; ++k)
        for (int a = 0; a < 3; ++a) u[a] += s.w[k] * fields_[std::size_t(s.node[k]) * kComps + a];
    }
    if (geom_.dimension == 2) u[2] = 0;
  }
  Grid grid_view() const {
    Grid g;
    const fluid::GridView f = port_->grid();
    g.dim = f.dim;
    g.n = f.n;
    g.periodic = f.periodic;
    g.fluid = f.fluid;
    return g;
  }
  void xi_of(const dem::ParticleStore& p, std::size_t i, double xi[3]) const {
    xi[0] = (p.x[i] - geom_.lo[0]) / dx_;
    xi[1] = (p.y[i] - geom_.lo[1]) / dx_;
    xi[2] = geom_.dimension == 3 ? (p.z[i] - geom_.lo[2]) / dx_ : 0.5;
  }

  scene::Geometry geom_;
  std::string paper_case_ = "none";  ///< simulation.paper_case: report the paper's groups
  Config c_;
  double sigma_width_ = 0;
  std::string sigma_where_;  ///< where coupling.filter_width came from (deck line, --set)
  fluid::FluidPort* port_ = nullptr;
  dem::ParticleModule* pm_ = nullptr;
  std::shared_ptr<FluidForce> force_;
  double dx_ = 1, dt_ = 1, rho_f_ = 1000, mu_ = 1e-3, mobility_ = 0, sigma_cells_ = 1;
  double self_overlap_ = 0;  ///< 1/m³, the kernel's self-overlap 1/(2√π σ)³ (§5.9 screening)
  std::vector<double> fields_, scratch_;  ///< kComps per node
  std::vector<double> div_;               ///< ∇·σ, 3 per node (lattice)
  detail::FilterLinks links_;             ///< the filter's open links on this grid
  std::vector<double> rho_, u_;           ///< lattice fields the particles saw this step
  std::vector<double> rho_new_, u_new_;   ///< as the next collision sees them (defect)
  std::vector<double> q_, back_;          ///< return_defect(): (Δu/ε per node, N per particle)
  std::vector<Cached> cache_;
  std::vector<Stencil> stencils_;
  long stencil_steps_ = -1, stencil_rebuilds_ = -1;
  bool cache_ok_ = false, ready_ = false, fields_static_ = false;
  long cache_rebuilds_ = -1;
  long develop_steps_ = 0;
  double develop_change_ = 0;
  // two-way accumulators (per node) and diagnostics
  std::vector<double> dep_;   ///< per node: φ, β, f (3)
  std::vector<double> dval_;  ///< per particle: what it deposits (φ, β, f), exchange()
  std::vector<std::array<Index, 2>> dspan_;  ///< per particle: its stencil's lowest, highest node
  long clamps_ = 0;
  bool warned_clamp_ = false;
  double eps_min_seen_ = 1, coupling_number_ = 0, defect_ = 0;
  double particle_force_[3] = {0, 0, 0};
  double hold_[3] = {0, 0, 0};   ///< hold_suspension: −W/V, N/m³ (on fluid and particles)
  double g_cpl_[3] = {0, 0, 0};  ///< m/s², the coupling's body acceleration on the particles
  // Coupling interval (fluid steps per loop step).
  static constexpr long long kMaxInterval = 100000;
  /// auto: the particles' largest displacement per interval at the flow's largest speed, in Δx.
  /// Over a frozen fluid 0.02 (the 2D decks' 9 fluid steps: 18 was no faster,
  /// docs/performance.md); over a live fluid 0.05 (tools/interval_study.py: D.1's Δp/Δp0 and
  /// particle velocity within 0.015 % of an exchange every step up to 0.07 Δx, and pipe3d is
  /// fastest there: 8 fluid steps for D.1, where the DEM's free flights still fit the skin).
  static constexpr double kIntervalDisplacement = 0.02, kLiveIntervalDisplacement = 0.05;
  /// s, the particles' Stokes relaxation time ρ_p d²/(18μ) (the largest particle's: the
  /// deck's diameter), auto's two-way bound on the interval
  double tau_p_bound() const {
    const double d = pm_->config().max_radius > 0 ? 2 * pm_->config().max_radius : 10e-6;
    return pm_->density() * d * d / (18 * mu_);
  }
  double interval_displacement() const {
    return frozen_fluid() ? kIntervalDisplacement : kLiveIntervalDisplacement;
  }
  long long interval_given_ = 0;  ///< 0: auto
  long interval_ = 1;
  double u_max_ = 0;  ///< m/s, the analytic flow's speed at the section's centre (0: none)
  std::string interval_where_;
  bool frozen_fluid() const {
    return !c_.two_way && (c_.fluid_field == "analytic" || c_.fluid_field == "steady");
  }
  /// Between exchange() and post_step(): an interval whose implicit momentum is not returned.
  bool pending_ = false;
  double pf_pending_[3] = {0, 0, 0};  ///< N, the particles' mean force of that interval
  bool interval_sums() const {
    return c_.two_way && !c_.explicit_exchange && interval_ > 1;
  }
  void choose_interval();
  // wall time spent in the coupling (s): node fields, particle hooks, exchange
  double wall_fields_ = 0, wall_hooks_ = 0, wall_exchange_ = 0;
};

// ------------------------------------------------------------------ deck

void CouplingModule::read(const scene::Deck& d) {
  paper_case_ = d.string("simulation.paper_case");
  c_.two_way = d.string("coupling.mode") == "two_way";
  c_.fluid_field = d.string("coupling.fluid_field");
  if (c_.two_way && d.given("coupling.fluid_field"))
    d.fail("coupling.fluid_field", "is for one_way runs: a two-way fluid is stepped every step");
  c_.steady_tol = d.real("coupling.steady_tolerance");
  c_.steady_max = d.integer("coupling.steady_max_steps");
  c_.kernel = d.string("coupling.kernel") == "hat" ? Kernel::kHat : Kernel::kPeskin4;
  c_.passes = static_cast<int>(d.integer("coupling.filter_passes"));
  if (d.either("coupling.filter_passes", "coupling.filter_width").second)
    sigma_width_ = d.real("coupling.filter_width"), sigma_where_ = d.where("coupling.filter_width");
  parse_drag_closure(d.string("coupling.drag"), c_.drag);
  c_.stress = d.boolean("coupling.stress_forces") && c_.fluid_field != "analytic";
  c_.buoyancy = d.boolean("coupling.buoyancy");
  c_.hold = d.boolean("coupling.hold_suspension");
  if (c_.hold && !c_.two_way)
    d.fail("coupling.hold_suspension", "acts on the fluid: it needs mode = \"two_way\"");
  c_.explicit_exchange = d.string("coupling.exchange") == "explicit";
  c_.eps_min = d.real("coupling.eps_min");
  const std::string sc = d.string("coupling.self_correction");
  c_.self_correction = sc == "on" || (sc == "auto" && c_.two_way && geom_.dimension == 3);
  c_.mobility_factor = d.real("coupling.self_mobility_factor");
  c_.drag_per_fluid_step = d.string("coupling.drag_update") == "fluid_step";
  c_.reference = d.string("coupling.reference");
  {
    const std::string iv = d.string("coupling.interval");
    interval_where_ = d.where("coupling.interval");
    if (iv != "auto") {
      char* end = nullptr;
      const long long v = std::strtoll(iv.c_str(), &end, 10);
      if (iv.empty() || *end != '\0' || v < 1 || v > kMaxInterval)
        d.fail("coupling.interval",
               fmt::format("\"{}\" is neither auto nor an integer from 1 to {}", iv, kMaxInterval));
      interval_given_ = v;
    }
  }
  c_.start_with_fluid = d.string("coupling.initial_velocity") == "fluid";
  if (c_.reference == "fixed_bed" &&
      !(geom_.periodic[0] && geom_.periodic[1] && (geom_.dimension == 2 || geom_.periodic[2])))
    d.fail("coupling.reference", "fixed_bed needs a fully periodic box");
  if (c_.two_way && geom_.dimension == 2)
    d.fail("coupling.mode",
           "two_way needs a 3D deck (simulation.dimension = 3): in 2D the particles are spheres "
           "whose centres move in a plane and a fluid fraction would need an arbitrary slab "
           "thickness; the paper's two-way runs are 3D. Use mode = \"one_way\" in 2D");
  if (c_.two_way && d.has("porosity"))
    d.fail("porosity", "a static [porosity] region and two-way coupling cannot be combined");
  if (c_.fluid_field == "analytic" &&
      !(geom_.shape == scene::Shape::kChannel || geom_.shape == scene::Shape::kPipe ||
        geom_.shape == scene::Shape::kDuct))
    d.fail("coupling.fluid_field", "analytic needs a channel, duct or pipe with a drive");
}

void CouplingModule::choose_interval() {
  // The flow's largest speed: the developed profile at the centre of the section.
  const fluid::GridView g = port_->grid();
  const double xi[3] = {0.5 * g.n[0], 0.5 * g.n[1], g.dim == 3 ? 0.5 * g.n[2] : 0.5};
  double u[3] = {0, 0, 0};
  const double ulat = port_->analytic_velocity(xi, u) ? std::abs(u[0]) : 0.0;
  u_max_ = ulat * dx_ / dt_;
  if (!frozen_fluid() && !c_.drag_per_fluid_step) {
    // A live fluid: the drag is held over the interval, which needs drag_update = fluid_step
    // (with sub_step the closure would follow the slip within a loop step, not the interval).
    if (interval_given_ > 1)
      throw DeckError("coupling.interval", interval_where_,
                      fmt::format("{} over a live fluid needs coupling.drag_update = "
                                  "\"fluid_step\" (the drag held over the interval); with "
                                  "\"sub_step\" the interval is 1",
                                  interval_given_));
    interval_ = 1;
    return;
  }
  if (interval_given_ > 0) {
    interval_ = static_cast<long>(interval_given_);
  } else {
    double m = ulat > 0 ? std::floor(interval_displacement() / ulat) : 1.0;
    // Two-way: the fluid feels the particles' reaction one interval late, and a particle
    // relaxes to the fluid it saw within τp. An interval of 5.5 τp let D.1 run away in its
    // aggregated state (t = 0.54 s at 8 fluid steps: a local coupling number of 1 per fluid
    // step), and no late state was run at intervals near τp, so auto keeps interval·Δt ≤ τp/2
    // (the paper's two-way decks: 1).
    if (c_.two_way) m = std::min(m, std::floor(0.5 * tau_p_bound() / dt_ + 1e-9));
    interval_ = static_cast<long>(std::clamp(m, 1.0, double(kMaxInterval)));
  }
}

// ------------------------------------------------------------------ fields

void CouplingModule::node_fields() {
  port_->fields(rho_, u_);
  const fluid::GridView g = port_->grid();
  const Index nbox = Index(rho_.size());
  fields_.resize(std::size_t(nbox) * kComps);  // every node written below (solid: zeros)
  const fluid::ExchangeFields* ex = port_->exchange();
  const double cu = dx_ / dt_, cf = rho_f_ * dx_ / (dt_ * dt_);
  const StressInput si{
      g.dim, g.n, g.periodic, g.fluid, rho_.data(), u_.data(), mu_ / rho_f_ * dt_ / (dx_ * dx_)};
  if (c_.stress) stress_divergence(si, div_);  // lattice force density, 3 per node
  const std::vector<double>& div = div_;
#pragma omp parallel for schedule(static)
  for (Index b = 0; b < nbox; ++b) {
    double* f = &fields_[std::size_t(b) * kComps];
    for (int q = 0; q < kComps; ++q) f[q] = 0.0;
    if (!g.fluid[b]) continue;
    const double eps = ex ? ex->eps[b] : 1.0;
    for (int a = 0; a < 3; ++a) f[a] = u_[3 * b + a] / eps * cu;
    f[3] = eps;
    if (c_.stress)
      for (int a = 0; a < 3; ++a) f[4 + a] = div[3 * b + a] * cf;
  }
  if (c_.passes > 0)  // the adjoint of the deposit filter (interpolation side)
    diffuse(grid_view(), links_, c_.passes, fields_.data(), kComps, scratch_, true);
  cache_ok_ = false;
}

const std::vector<Stencil>& CouplingModule::stencils(const dem::ParticleStore& p) {
  const dem::DemSolver& sv = solver();
  if (stencils_.size() == p.size() && stencil_steps_ == sv.steps() &&
      stencil_rebuilds_ == sv.rebuilds())
    return stencils_;
  const std::size_t n = p.size();
  stencils_.resize(n);
  const Grid g = grid_view();
#pragma omp parallel for schedule(static) if (n >= 512)
  for (std::size_t i = 0; i < n; ++i) {
    double xi[3];
    xi_of(p, i, xi);
    make_stencil(g, c_.kernel, xi, stencils_[i]);
  }
  stencil_steps_ = sv.steps();
  stencil_rebuilds_ = sv.rebuilds();
  return stencils_;
}

void CouplingModule::refresh_cache(const dem::ParticleStore& p) {
  const std::size_t n = p.size();
  cache_.resize(n);
  const bool analytic = c_.fluid_field == "analytic";
  const Stencil* st = analytic ? nullptr : stencils(p).data();
  const double cu = dx_ / dt_;
#pragma omp parallel for schedule(static) if (n >= dem::kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    Cached& c = cache_[i];
    double xi[3];
    xi_of(p, i, xi);
    const double vp = 4.0 / 3.0 * kPi * p.r[i] * p.r[i] * p.r[i];
    double acc[kComps] = {0, 0, 0, 1, 0, 0, 0};
    if (analytic) {
      double u[3];
      port_->analytic_velocity(xi, u);
      for (int a = 0; a < 3; ++a) acc[a] = u[a] * cu;
    } else {
      const Stencil& s = st[i];
      for (int q = 0; q < kComps; ++q) acc[q] = 0;
      for (int k = 0; k < s.count; ++k) {
        const double* f = &fields_[std::size_t(s.node[k]) * kComps];
        for (int q = 0; q < kComps; ++q) acc[q] += s.w[k] * f[q];
      }
      if (s.count == 0) acc[3] = 1;
    }
    for (int a = 0; a < 3; ++a) {
      c.u[a] = acc[a];
      c.fr[a] = vp * acc[4 + a];
    }
    if (geom_.dimension == 2) c.u[2] = 0, c.fr[2] = 0;
    c.eps = std::clamp(acc[3], c_.eps_min, 1.0);
    c.M = c_.self_correction ? screened_mobility(2 * p.r[i], vp, c.eps) : 0.0;
    // A frozen particle's slip is the fluid velocity, fixed during the fluid step: one closure
    // evaluation per fluid step.
    c.K = -1;
    if (p.flags[i] & dem::kFrozen) {
      c.K = closure_K(2 * p.r[i], c.eps,
                      std::sqrt(c.u[0] * c.u[0] + c.u[1] * c.u[1] + c.u[2] * c.u[2]), c.M);
      c.s_ref = 0, c.band = std::numeric_limits<double>::infinity();
    }
  }
  cache_ok_ = true;
  cache_rebuilds_ = solver().rebuilds();
}

/// The self-mobility M = C/(μσ) of an isolated particle (physics.md §5.9), screened by the
/// other particles around it (derived here, docs/validation.md "self-induced velocity"): for
/// a Gaussian-regularised point force in a Brinkman medium of drag β per volume, the
/// Gaussian-weighted velocity at the centre is the clear-fluid value times
/// S(x) = 1 − √π x e^{x²} erfc(x), x = σ √(β/(μ ε)). β is that of the background: the solid
/// fraction at the particle less its own share V_p/(2√π σ)^3 (the kernel's self-overlap),
/// with the closure's K at zero slip. S → 1 for a lone particle, → 1/(2x²) in a dense bed,
/// where the interpolated velocity already is the mean the closure wants.
double CouplingModule::screened_mobility(double d, double vp, double eps) const {
  const double sigma = sigma_cells_ * dx_;
  const double self = vp * self_overlap_;
  const double phi_bg = std::max(0.0, 1 - eps - self);
  if (phi_bg <= 0) return mobility_;
  const double K0 = drag_coefficient(c_.drag, DragInput{mu_, rho_f_, d, eps, 0.0});
  const double x = sigma * std::sqrt(phi_bg / vp * K0 / (mu_ * eps));
  const double S = x < 5 ? 1 - std::sqrt(kPi) * x * std::exp(x * x) * std::erfc(x)
                         : 1 / (2 * x * x) - 3 / (4 * x * x * x * x) + 15 / (8 * std::pow(x, 6));
  return mobility_ * std::clamp(S, 0.0, 1.0);
}

void FluidForce::add(const dem::ParticleStore& p, Real, dem::ForceArrays f) {
  if (!m_->ready()) return;
  ScopeTimer timer(m_->hook_seconds());
  if (!m_->cache_valid(p)) m_->refresh_cache(p);
  const auto& c = m_->cache();
  for (std::size_t i = 0; i < p.size(); ++i) {
    f.fx[i] += c[i].fr[0];
    f.fy[i] += c[i].fr[1];
    f.fz[i] += c[i].fr[2];
  }
  m_->add_epoch_ = m_->epoch_;
  m_->add_rebuilds_ = m_->solver().rebuilds();
}

void FluidForce::drag(const dem::ParticleStore& p, Real, dem::DragArrays d) {
  if (!m_->ready()) return;
  ScopeTimer timer(m_->hook_seconds());
  if (!m_->cache_valid(p)) m_->refresh_cache(p);
  auto& c = m_->cache();
  const std::size_t n = p.size();
  bool fixed = true;
#pragma omp parallel for schedule(static) reduction(&& : fixed) if (n >= dem::kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const double sx = c[i].u[0] - p.vx[i], sy = c[i].u[1] - p.vy[i], sz = c[i].u[2] - p.vz[i];
    d.K[i] = m_->cached_K(c[i], 2 * p.r[i], std::sqrt(sx * sx + sy * sy + sz * sz));
    d.ux[i] = c[i].u[0];
    d.uy[i] = c[i].u[1];
    d.uz[i] = c[i].u[2];
    fixed = fixed && std::isinf(c[i].band);
  }
  m_->drag_static_ = fixed;
  m_->drag_epoch_ = m_->epoch_;
  m_->drag_rebuilds_ = m_->solver().rebuilds();
}

void CouplingModule::fluid_force_field(const dem::ParticleStore& p, std::string& name, int& comps,
                                       std::vector<double>& v) {
  name = "fluid_force";
  comps = 3;
  const std::size_t n = p.size();
  v.assign(3 * n, 0.0);
  if (!ready_) return;
  if (!cache_valid(p)) refresh_cache(p);
  for (std::size_t i = 0; i < n; ++i) {
    const double w[3] = {cache_[i].u[0] - p.vx[i], cache_[i].u[1] - p.vy[i],
                         cache_[i].u[2] - p.vz[i]};
    const double slip = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    const double K = cached_K(cache_[i], 2 * p.r[i], slip);
    for (int a = 0; a < 3; ++a) v[3 * i + a] = K * w[a] + cache_[i].fr[a] + p.m[i] * g_cpl_[a];
  }
}

// ------------------------------------------------------------------ time loop

void CouplingModule::develop() {
  // Bring the LBM flow to its steady state (one-way "steady"): compare u every 100 steps.
  std::vector<double> rho, u0, u1;
  port_->fields(rho, u0);
  const long chunk = 100;
  for (develop_steps_ = 0; develop_steps_ < c_.steady_max; develop_steps_ += chunk) {
    stop_point("the flow's development (coupling.fluid_field = \"steady\")");
    port_->advance(chunk);
    port_->fields(rho, u1);
    double du = 0, um = 0;
    for (std::size_t k = 0; k < u1.size(); ++k) {
      du = std::max(du, std::abs(u1[k] - u0[k]));
      um = std::max(um, std::abs(u1[k]));
    }
    develop_change_ = um > 0 ? du / um : 0;
    u0.swap(u1);
    if (develop_change_ < c_.steady_tol) {
      develop_steps_ += chunk;
      break;
    }
  }
}

void CouplingModule::initialize() {
  sigma_cells_ = filter_sigma(c_.kernel, c_.passes);
  self_overlap_ = 1 / std::pow(2 * std::sqrt(kPi) * sigma_cells_ * dx_, 3);
  if (c_.passes > 0) links_ = detail::filter_links(grid_view());
  if (c_.self_correction) mobility_ = c_.mobility_factor / (mu_ * sigma_cells_ * dx_);
  if (!c_.two_way && c_.fluid_field == "steady") {
    develop();
    port_->set_frozen(true);
  } else if (!c_.two_way && c_.fluid_field == "analytic") {
    port_->set_frozen(true);
  }
  fields_static_ = port_->frozen();
  update_particle_acceleration();
  if (c_.two_way) exchange();  // ε of the initial particles before the first fluid step
  node_fields();
  ready_ = true;
  dem::DemSolver& s = pm_->solver();
  if (c_.start_with_fluid) {
    dem::ParticleStore& p = s.particles();
    refresh_cache(p);
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.flags[i] & (dem::kFrozen | dem::kDriven)) continue;
      p.vx[i] = cache_[i].u[0], p.vy[i] = cache_[i].u[1], p.vz[i] = cache_[i].u[2];
    }
  }
  s.initialize();  // initial forces, now with the fluid's
  s.clear_drag_accumulators();
}

void CouplingModule::update_particle_acceleration() {
  const dem::DemConfig& dc = pm_->config();  // the deck's gravity
  const double g[3] = {dc.gravity.x, dc.gravity.y, dc.gravity.z};
  const fluid::GridView fg = port_->grid();
  const double cf = rho_f_ * dx_ / (dt_ * dt_), rho_p = pm_->density();
  for (int a = 0; a < 3; ++a) {
    g_cpl_[a] = (c_.stress ? fg.G[a] * cf / rho_p : 0.0) -
                (c_.buoyancy ? rho_f_ / rho_p * g[a] : 0.0) + hold_[a] / rho_p;
    if (geom_.dimension == 2 && a == 2) g_cpl_[a] = 0;
  }
  pm_->solver().set_gravity(
      dem::V3{g[0] + g_cpl_[0], g[1] + g_cpl_[1], geom_.dimension == 3 ? g[2] + g_cpl_[2] : 0.0});
}

bool FluidForce::add_unchanged(const dem::ParticleStore& p) const {
  return m_->ready() && m_->add_epoch_ == m_->epoch_ &&
         m_->add_rebuilds_ == m_->solver().rebuilds() && m_->cache_valid(p);
}

bool FluidForce::drag_unchanged(const dem::ParticleStore& p) const {
  return m_->ready() && m_->drag_epoch_ == m_->epoch_ && m_->drag_static_ &&
         m_->drag_rebuilds_ == m_->solver().rebuilds() && m_->cache_valid(p);
}

void CouplingModule::pre_step() {
  ++epoch_;
  ScopeTimer timer(wall_fields_);
  if (!fields_static_) node_fields();
  cache_ok_ = false;
  pm_->solver().clear_drag_accumulators();
}

void CouplingModule::step() {
  ScopeTimer timer(wall_exchange_);
  if (c_.two_way) exchange();
}

void CouplingModule::post_step() {
  if (!pending_) return;
  ScopeTimer timer(wall_exchange_);
  settle_interval();
}

void CouplingModule::exchange() {
  // Deposit (physics.md §5.5–5.8): per node φ (solid volume / ΔV), β, explicit force (3).
  constexpr int kD = 5;
  const fluid::GridView g = port_->grid();
  const Index nbox = Index(g.n[0]) * g.n[1] * g.n[2];
  dep_.resize(std::size_t(nbox) * kD);  // zeroed by the scatter, each thread its own nodes
  const dem::ParticleStore& p = pm_->solver().particles();
  const Grid gv = grid_view();
  const double dV = dx_ * dx_ * dx_;
  // kg/s → lattice, N → lattice force; over a loop step of interval_ fluid steps the fluid
  // receives the particles' mean force J/T at each of them (T = interval_ Δt): J in all
  const auto [cK, cF, cFsi, inv_dt] = exchange_units();
  const bool have_acc = ready_ && !p.kdt.empty();
  double pf[3] = {0, 0, 0};
  const std::vector<Stencil>& st = stencils(p);
  // Each particle's values (φ, β, the reaction), then the scatter: every thread owns a range
  // of nodes and adds to it, in slot order, every particle's share that falls there. Each
  // node's sum has the same terms in the same order as one thread's: the same bits for any
  // thread count.
  const std::size_t n = p.size();
  dval_.resize(n * kD);
  dspan_.resize(n);
#pragma omp parallel for schedule(static) if (n >= 512)
  for (std::size_t i = 0; i < n; ++i) {
    const Stencil& s = st[i];
    Index lo = nbox, hi = -1;
    for (int k = 0; k < s.count; ++k) lo = std::min(lo, s.node[k]), hi = std::max(hi, s.node[k]);
    dspan_[i] = {lo, hi};
    double* d = &dval_[i * kD];
    d[0] = 4.0 / 3.0 * kPi * p.r[i] * p.r[i] * p.r[i] / dV;
    d[1] = d[2] = d[3] = d[4] = 0;
    if (have_acc) {
      // J: the impulse the particle received from the hook over the sub-steps of this loop
      // step, drag and resolved stress (the DEM sums both half kicks of every sub-step)
      d[1] = p.kdt[i] * inv_dt * cK;  // β: implicit part (semi-implicit), coupling number
      d[2] = -(p.jx[i] * inv_dt) * cF;
      d[3] = -(p.jy[i] * inv_dt) * cF;
      d[4] = -(p.jz[i] * inv_dt) * cF;
    }
  }
  if (have_acc)
    for (std::size_t i = 0; i < n; ++i) {  // slot order
      pf[0] += p.jx[i] * inv_dt, pf[1] += p.jy[i] * inv_dt, pf[2] += p.jz[i] * inv_dt;
    }
#pragma omp parallel if (n >= 512)
  {
    const Index nt = omp_get_num_threads(), t = omp_get_thread_num();
    const Index lo = nbox * t / nt, hi = nbox * (t + 1) / nt;
    std::fill(dep_.begin() + lo * kD, dep_.begin() + hi * kD, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      if (dspan_[i][1] < lo || dspan_[i][0] >= hi) continue;  // no node of this thread's
      const Stencil& s = st[i];
      const double* d = &dval_[i * kD];
      for (int k = 0; k < s.count; ++k) {
        const Index b = s.node[k];
        if (b < lo || b >= hi) continue;
        double* o = &dep_[std::size_t(b) * kD];
        for (int q = 0; q < kD; ++q) o[q] += s.w[k] * d[q];
      }
    }
  }
  if (c_.passes > 0) diffuse(gv, links_, c_.passes, dep_.data(), kD, scratch_);
  // hold_suspension: the mean pressure gradient −W/V that carries the particles' net weight W,
  // acting like the fluid's body force on both phases: ε (−W/V) on the fluid, V_p (−W/V) on
  // each particle (total momentum input zero).
  if (c_.hold) {
    const dem::DemConfig& dc = pm_->config();
    const double gvec[3] = {dc.gravity.x, dc.gravity.y, dc.gravity.z};
    double W[3] = {0, 0, 0};
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.flags[i] & dem::kFrozen) continue;
      const double vp = 4.0 / 3.0 * kPi * p.r[i] * p.r[i] * p.r[i];
      const double mnet = p.m[i] - (c_.buoyancy ? rho_f_ * vp : 0.0);
      for (int a = 0; a < 3; ++a) W[a] += mnet * gvec[a];
    }
    double V = 1;
    for (int k = 0; k < geom_.dimension; ++k) V *= geom_.extent(k);
    for (int a = 0; a < 3; ++a) hold_[a] = -W[a] / V;
    update_particle_acceleration();
  }
  const double hold_lu[3] = {hold_[0] * cF * dx_ * dx_ * dx_, hold_[1] * cF * dx_ * dx_ * dx_,
                             hold_[2] * cF * dx_ * dx_ * dx_};  // N/m³ → lattice
  fluid::ExchangeFields& ex = *port_->exchange();
  long clamps = 0;
  double emin = 1, cmax = 0;
  static constexpr double kZero[3] = {0, 0, 0};
#pragma omp parallel for schedule(static) reduction(+ : clamps) reduction(min : emin) \
    reduction(max : cmax)
  for (Index b = 0; b < nbox; ++b) {
    if (!g.fluid[b]) continue;
    const double* o = &dep_[std::size_t(b) * kD];
    double eps = 1 - o[0];
    if (eps < c_.eps_min) eps = c_.eps_min, ++clamps;
    emin = std::min(emin, eps);
    ex.eps[b] = eps;
    // Explicit: the spread impulse, −Σ W J_p/Δt (exact Newton's third law). Semi-implicit
    // adds −β(u^{n+1} − u^n) with u^{n+1} implicit in the sweep: the same force at steady state
    // (no spurious smoothing by the kernel width, which the form −β(u^{n+1} − v̄_p) has), and
    // unconditionally damped for any β (physics.md §5.8; note in docs/validation.md).
    const double kb = c_.explicit_exchange || u_.empty() ? 0.0 : o[1] / eps;
    const double* un = u_.empty() ? kZero : &u_[3 * b];  // (kb = 0 before the first step)
    ex.kb[b] = kb;
    ex.fx[b] = o[2] + eps * hold_lu[0] + kb * un[0];
    ex.fy[b] = o[3] + eps * hold_lu[1] + kb * un[1];
    ex.fz[b] = o[4] + eps * hold_lu[2] + kb * un[2];
    // coupling number β Δt/(ρ_f ε): β of the explicit or implicit drag on this node
    cmax = std::max(cmax, o[1] / eps);
  }
  clamps_ += clamps;
  if (clamps > 0 && !warned_clamp_) {
    warned_clamp_ = true;
    fmt::print(stderr,
               "lbdem: warning: coupling.eps_min: the fluid fraction fell below {:g} at {} "
               "node(s) and was clamped (counted in series.csv: coupling_clamps); widen the "
               "kernel (coupling.filter_passes) or lower coupling.eps_min\n",
               c_.eps_min, clamps);
  }
  eps_min_seen_ = std::min(eps_min_seen_, emin);
  coupling_number_ = std::max(coupling_number_, cmax);
  if (have_acc && interval_sums()) {
    // An interval over a live fluid: its collisions' velocities are summed by the fluid
    // (ExchangeFields::usum); the implicit term's momentum is returned once they are known,
    // after the fluid's steps (post_step, settle_interval), and the balance is closed there.
    for (auto& v : ex.usum) v.assign(std::size_t(nbox), 0.0);
    for (int a = 0; a < 3; ++a) pf_pending_[a] = pf[a];
    pending_ = true;
  } else if (have_acc) {
    // Momentum given to the fluid with the velocity its next collision will use, against the
    // impulse the particles received (physics.md §3.4): exact for explicit exchange.
    // (explicit exchange: kb = 0, the force does not depend on u: no macroscopic pass)
    double back[3] = {0, 0, 0};  // N: the implicit term's defect given to the particles
    if (!c_.explicit_exchange) {
      port_->fields(rho_new_, u_new_);
      return_defect(g, gv, st, cK, cFsi, nullptr, back);
    }
    close_balance(g, pf, back, [&](Index b, Index, double* f) {
      const double e = ex.eps[b], kb = ex.kb[b];
      const double* un = kb != 0 ? &u_new_[3 * b] : kZero;
      f[0] = (ex.fx[b] - e * hold_lu[0] - kb * un[0]) * cFsi;
      f[1] = (ex.fy[b] - e * hold_lu[1] - kb * un[1]) * cFsi;
      f[2] = (ex.fz[b] - e * hold_lu[2] - kb * un[2]) * cFsi;
    });
  }
}

void CouplingModule::return_defect(const fluid::GridView& g, const Grid& gv,
                                   const std::vector<Stencil>& st, double cK, double cFsi,
                                   const std::vector<double>* usum, double back[3]) {
  // The semi-implicit term gives the fluid kb_b(u_b^n − u_b^{n+1}) besides the spread impulse,
  // while the particles' impulse J was taken with u^n: the pair's total momentum changes by
  // D = Σ_b kb_b(u_b^{n+1} − u_b^n) per step, which accumulates over a transient (issue 17,
  // item 0). With kb_b = Σ_p (F w_p)_b β_p / ε_b (the filtered deposit F of each particle's
  // stencil w_p), D = Σ_p β_p ⟨w_p, Fᵀ q⟩, q_b = (u_b^{n+1} − u_b^n)/ε_b: each particle's share is
  // its β times the kernel interpolation of Fᵀq, as its drag interpolates the fluid. That share
  // is given to the particle now, as the drag it would have felt from the fluid's implicit
  // velocity: total momentum exact to round-off over any number of steps. The fluid keeps its
  // implicit damping (stable for any coupling number); the kick is (β Δt/m) ⟨w, Fᵀq⟩, the
  // particle's own drag rate times the fluid's velocity change over the step. Frozen and driven
  // particles keep theirs (their constraint takes momentum anyway).
  // Over an interval of M collisions with the anchor u^n held, D = Σ_b kb_b Σ_k (u_b^k − u_b^n):
  // q_b = (Σ_k u_b^k − M u_b^n)/ε_b from the fluid's sums, and the kick is the same (β T/m)
  // times the interpolated q/M (T = M Δt).
  const fluid::ExchangeFields& ex = *port_->exchange();
  const Index nbox = Index(g.n[0]) * g.n[1] * g.n[2];
  // The open ends' nodes (an inlet and an outlet) are left out of an interval's return: their
  // populations are set by the boundary condition after each sweep, so the implicit term never
  // acts there, and their collisions' velocities are not the macroscopic ones of u_.
  const double M = usum ? double(interval_) : 1.0;
  const Index nx = g.n[0];
  q_.resize(3 * std::size_t(nbox));
#pragma omp parallel for schedule(static)
  for (Index b = 0; b < nbox; ++b) {
    for (int a = 0; a < 3; ++a) q_[3 * b + a] = 0.0;
    if (!g.fluid[b] || ex.kb[b] == 0) continue;
    if (usum && g.open_x && (b % nx == 0 || b % nx == nx - 1)) continue;
    const double ie = 1 / ex.eps[b];
    for (int a = 0; a < 3; ++a)
      q_[3 * b + a] =
          usum ? (usum[a][b] - M * u_[3 * b + a]) * ie : (u_new_[3 * b + a] - u_[3 * b + a]) * ie;
  }
  if (c_.passes > 0) diffuse(gv, links_, c_.passes, q_.data(), 3, scratch_, true);
  dem::ParticleStore& p = pm_->solver().particles();
  const double inv_T = 1.0 / (dt_ * M), cb = cFsi / M;
  const std::size_t n = p.size();
  back_.assign(3 * n, 0.0);
#pragma omp parallel for schedule(static) if (n >= 512)
  for (std::size_t i = 0; i < n; ++i) {
    if (p.flags[i] & (dem::kFrozen | dem::kDriven)) continue;
    const double beta = p.kdt[i] * inv_T * cK;  // as deposited (exchange())
    if (beta == 0) continue;
    const Stencil& s = st[i];
    double w[3] = {0, 0, 0};
    for (int k = 0; k < s.count; ++k)
      for (int a = 0; a < 3; ++a) w[a] += s.w[k] * q_[3 * std::size_t(s.node[k]) + a];
    for (int a = 0; a < 3; ++a) back_[3 * i + a] = beta * w[a] * cb;  // N, mean over T
    const double dv = dt_ * M * p.inv_m[i];  // N → m/s over the loop step
    p.vx[i] += dv * back_[3 * i];
    p.vy[i] += dv * back_[3 * i + 1];
    if (g.dim == 3) p.vz[i] += dv * back_[3 * i + 2];
  }
  for (std::size_t i = 0; i < n; ++i)  // slot order: the same bits for any thread count
    for (int a = 0; a < 3; ++a) back[a] += back_[3 * i + a];
}

void CouplingModule::settle_interval() {
  pending_ = false;
  const fluid::GridView g = port_->grid();
  const Grid gv = grid_view();
  const dem::ParticleStore& p = pm_->solver().particles();
  const std::vector<Stencil>& st = stencils(p);  // the positions of the exchange
  const auto [cK, cF, cFsi, inv_T] = exchange_units();
  (void)cF, (void)inv_T;
  const fluid::ExchangeFields& ex = *port_->exchange();
  double back[3] = {0, 0, 0};
  return_defect(g, gv, st, cK, cFsi, ex.usum, back);
  // The fluid's momentum from the exchange over the interval, per collision k:
  // f_b − ε_b·hold − kb_b u_b^k, summed over the M collisions (M f − kb Σ_k u^k), as a mean
  // force; rows in parallel, added in row order (the same bits for any thread count).
  const double M = double(interval_);
  const double hl = cF * dx_ * dx_ * dx_;
  const double hold_lu[3] = {hold_[0] * hl, hold_[1] * hl, hold_[2] * hl};
  const Index nx = g.n[0];
  close_balance(g, pf_pending_, back, [&](Index b, Index r, double* out) {
    // the open ends: the boundary condition replaces their populations, and return_defect
    // leaves them out; the balance counts what the exchange gave there at the anchor u^n
    const bool open = g.open_x && (b == r * nx || b == (r + 1) * nx - 1);
    const double e = ex.eps[b], kb = ex.kb[b];
    const double f[3] = {ex.fx[b], ex.fy[b], ex.fz[b]};
    for (int a = 0; a < 3; ++a)
      out[a] = (M * (f[a] - e * hold_lu[a]) - kb * (open ? M * u_[3 * b + a] : ex.usum[a][b])) *
               (cFsi / M);
  });
}

// ------------------------------------------------------------------ checkpoint

// What the coupling carries from one fluid step to the next: the hook epochs and slot orders
// (they decide whether the DEM keeps its hook arrays), the diagnostics of series.csv and their
// warned-once flag, hold_suspension's gradient, and — when the fluid is frozen (one-way steady
// or analytic) — the node fields computed once. Everything else is rebuilt at every fluid step
// (node fields, interpolation cache, deposit) or is a pure function of the positions (kernel
// stencils: recomputed after a restart, same bits). The exchange fields belong to the fluid.
void CouplingModule::save(io::State& s) const {
  s.put("coupling/counters",
        std::vector<std::int64_t>{epoch_, add_epoch_, drag_epoch_, add_rebuilds_, drag_rebuilds_,
                                  clamps_, develop_steps_});
  s.put("coupling/flags",
        std::vector<std::uint8_t>{drag_static_, warned_clamp_, fields_static_, ready_});
  s.put("coupling/diagnostics",
        std::vector<double>{eps_min_seen_, coupling_number_, defect_, develop_change_,
                            particle_force_[0], particle_force_[1], particle_force_[2]});
  s.put("coupling/hold", std::vector<double>(hold_, hold_ + 3));
  s.put("coupling/particle_acceleration", std::vector<double>(g_cpl_, g_cpl_ + 3));
  s.put("coupling/wall_s", std::vector<double>{wall_fields_, wall_hooks_, wall_exchange_});
  if (fields_static_) {
    s.put("coupling/static/fields", fields_);
    s.put("coupling/static/rho", rho_);
    s.put("coupling/static/u", u_);
  }
}

void CouplingModule::load(const io::State& s) {
  const auto& c = s.get<std::int64_t>("coupling/counters", 7);
  epoch_ = c[0], add_epoch_ = c[1], drag_epoch_ = c[2], add_rebuilds_ = c[3];
  drag_rebuilds_ = c[4], clamps_ = c[5], develop_steps_ = c[6];
  const auto& f = s.get<std::uint8_t>("coupling/flags", 4);
  drag_static_ = f[0] != 0, warned_clamp_ = f[1] != 0;
  if ((f[2] != 0) != fields_static_)
    throw io::StateError("checkpoint entry 'coupling/flags': the fluid field was " +
                         std::string(f[2] ? "frozen" : "stepped") + " in the checkpoint, " +
                         (fields_static_ ? "frozen" : "stepped") + " in this run");
  ready_ = f[3] != 0;
  const auto& d = s.get<double>("coupling/diagnostics", 7);
  eps_min_seen_ = d[0], coupling_number_ = d[1], defect_ = d[2], develop_change_ = d[3];
  for (int a = 0; a < 3; ++a) particle_force_[a] = d[4 + a];
  const auto& h = s.get<double>("coupling/hold", 3);
  const auto& g = s.get<double>("coupling/particle_acceleration", 3);
  for (int a = 0; a < 3; ++a) hold_[a] = h[a], g_cpl_[a] = g[a];
  const auto& w = s.get<double>("coupling/wall_s", 3);
  wall_fields_ = w[0], wall_hooks_ = w[1], wall_exchange_ = w[2];
  if (fields_static_) {
    fields_ = s.get<double>("coupling/static/fields", fields_.size());
    rho_ = s.get<double>("coupling/static/rho", rho_.size());
    u_ = s.get<double>("coupling/static/u", u_.size());
  }
  // Rebuilt at the next use (pre_step invalidates the cache anyway).
  cache_ok_ = false;
  stencil_steps_ = stencil_rebuilds_ = -1;
}

// ------------------------------------------------------------------ diagnostics

void CouplingModule::series(scene::NamedValues& out) const {
  if (!c_.two_way) return;
  out.emplace_back("coupling_eps_min", eps_min_seen_);
  out.emplace_back("coupling_clamps", double(clamps_));
  out.emplace_back("coupling_number_max", coupling_number_);
  out.emplace_back("coupling_momentum_defect", defect_);
  out.emplace_back("coupling_force_x", particle_force_[0]);
  out.emplace_back("coupling_force_y", particle_force_[1]);
  out.emplace_back("coupling_force_z", particle_force_[2]);
}

void CouplingModule::reference_results(scene::NamedValues& out) const {
  const dem::ParticleStore& p = pm_->solver().particles();
  const dem::DemConfig& dc = pm_->config();
  const double d = 2 * dc.max_radius, a = 0.5 * d;
  double V = 1;
  for (int k = 0; k < geom_.dimension; ++k) V *= geom_.extent(k);
  const bool cube = geom_.periodic[0] && geom_.periodic[1] && geom_.periodic[2] &&
                    geom_.extent(0) == geom_.extent(1) && geom_.extent(1) == geom_.extent(2);
  if (c_.reference == "settling") {
    const double g[3] = {dc.gravity.x, dc.gravity.y, dc.gravity.z};
    const double gn = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if (gn == 0 || p.size() == 0) return;
    double v = 0;
    long n = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.flags[i] & dem::kFrozen) continue;
      v += (p.vx[i] * g[0] + p.vy[i] * g[1] + p.vz[i] * g[2]) / gn;
      ++n;
    }
    v /= double(std::max<long>(n, 1));
    const double rho_p = pm_->density();
    const double Ut = (rho_p - (c_.buoyancy ? rho_f_ : 0.0)) * gn * d * d / (18 * mu_);
    // Hasimoto (1959), simple cubic array of spheres: U/U_t = 1 − 2.837 a/L + 4.19 (a/L)³
    const double aL = cube ? a / geom_.extent(0) : 0.0;
    const double ref = Ut * (c_.two_way ? 1 - 2.837 * aL + 4.19 * aL * aL * aL : 1.0);
    out.emplace_back("settling_velocity", v);
    out.emplace_back("settling_reference", ref);
    out.emplace_back("settling_error", std::abs(v - ref) / ref);
  } else if (c_.reference == "fixed_bed") {
    // Steady periodic bed: the drive per total volume ε̄ρ_f G balances the drag n K u_int, and
    // Δp/L ≡ ρ_f G (the body force stands for −dp/dx); the closure predicts n K(ε) (U_s/ε)/ε.
    std::vector<double> rho, u;
    port_->fields(rho, u);
    const fluid::GridView g = port_->grid();
    const Index nbox = Index(rho.size());
    double us = 0;
    Index nf = 0;
    for (Index b = 0; b < nbox; ++b)
      if (g.fluid[b]) us += u[3 * b], ++nf;
    us = us / double(nf) * dx_ / dt_;
    double vs = 0;
    for (std::size_t i = 0; i < p.size(); ++i) vs += 4.0 / 3.0 * kPi * p.r[i] * p.r[i] * p.r[i];
    const double phi = vs / V, eps = 1 - phi;
    const double nd = double(p.size()) / V;
    const double dpdx = g.G[0] * rho_f_ * dx_ / (dt_ * dt_);
    const double K = drag_coefficient(c_.drag, DragInput{mu_, rho_f_, d, eps, us / eps});
    const double closure = nd * K * (us / eps) / eps;
    const double ergun = 150 * mu_ * phi * phi * us / (eps * eps * eps * d * d) +
                         1.75 * rho_f_ * phi * us * us / (eps * eps * eps * d);
    const double ck = 180 * mu_ * phi * phi * us / (eps * eps * eps * d * d);
    out.emplace_back("fixed_bed_superficial_velocity", us);
    out.emplace_back("fixed_bed_dpdx", dpdx);
    out.emplace_back("fixed_bed_dpdx_closure", closure);
    out.emplace_back("fixed_bed_error", std::abs(dpdx - closure) / closure);
    out.emplace_back("fixed_bed_dpdx_ergun", ergun);
    out.emplace_back("fixed_bed_ergun_deviation", (dpdx - ergun) / ergun);
    out.emplace_back("fixed_bed_dpdx_carman_kozeny", ck);
  }
}

void CouplingModule::results(scene::NamedValues& out) const {
  reference_results(out);
  out.emplace_back("coupling_wall_s", wall_fields_ + wall_hooks_ + wall_exchange_);
  out.emplace_back("coupling_wall_fields_s", wall_fields_);
  out.emplace_back("coupling_wall_particles_s", wall_hooks_);
  out.emplace_back("coupling_wall_exchange_s", wall_exchange_);
  if (develop_steps_ > 0) {
    out.emplace_back("coupling_develop_steps", double(develop_steps_));
    out.emplace_back("coupling_develop_change", develop_change_);
  }
  if (c_.two_way) {
    out.emplace_back("coupling_eps_min", eps_min_seen_);
    out.emplace_back("coupling_clamps", double(clamps_));
    out.emplace_back("coupling_number_max", coupling_number_);
  }
}

void CouplingModule::check_health(long step) const {
  if (!c_.two_way || !port_->exchange()) return;
  const fluid::ExchangeFields& ex = *port_->exchange();
  for (std::size_t b = 0; b < ex.eps.size(); ++b)
    if (!std::isfinite(ex.eps[b]) || !std::isfinite(ex.kb[b]) || !std::isfinite(ex.fx[b]) ||
        !std::isfinite(ex.fy[b]) || !std::isfinite(ex.fz[b]))
      throw WatchdogError(fmt::format(
          "coupling fields not finite at step {}: node {} has ε = {:g}, β/ε = {:g}, f = ({:g}, "
          "{:g}, {:g}) (lattice units); check the particles' velocities and the drag closure",
          step, b, ex.eps[b], ex.kb[b], ex.fx[b], ex.fy[b], ex.fz[b]));
  // Explicit: the fluid's force is held over the loop step (interval_ fluid steps), so the
  // number that must stay below 1 is β·T/(ρ_f ε), T = interval_·Δt.
  if (c_.explicit_exchange && coupling_number_ * double(interval_) > 1)
    throw WatchdogError(fmt::format(
        "explicit coupling unstable at step {}: coupling number β·Δt/(ρ_f ε) = {:.3g}{} > 1; use "
        "coupling.exchange = \"semi_implicit\"{} or widen the kernel (coupling.filter_passes)",
        step, coupling_number_,
        interval_ > 1 ? fmt::format(" × coupling interval {}", interval_) : std::string{},
        interval_ > 1 ? ", a shorter coupling.interval" : ""));
}

void CouplingModule::report_paper_groups(Report& r, double U_max, double d) const {
  // The paper's groups (physics.md §1.3, §1.6) with U the mean inlet velocity.
  const bool pipe = geom_.shape == scene::Shape::kPipe;
  const double U = U_max * (pipe ? 0.5 : 2.0 / 3.0);
  const double W = pipe ? 2 * geom_.radius : geom_.height();
  const auto& mat = pm_->config().pair;
  const PaperGroups g = paper_groups(rho_f_, mu_, U, W, pm_->density(), mat.E, mat.gamma, d);
  const Table2Row* row = table2_row(paper_case_);
  auto vs = [&](double v) { return fmt::format("Table 2 {}: {:g}", row->name, v); };
  r.add("paper U (mean inlet velocity)", U, "m/s", fmt::format("Table 1: {:g}", row->U));
  r.add("paper Re = ρ_f R_cyl U/μ (as printed)", g.Re_R, "-", vs(row->Re));
  r.add("paper Re with 2R_cyl (H in 2D)", g.Re_2R, "-", vs(row->Re));
  r.add("paper λ = E*/(ρ_p U²)", g.lambda, "-", vs(row->lambda));
  r.add("paper φ = γ/(ρ_p U² R), R = R* = r/2", g.phi_Rstar, "-", vs(row->phi));
  r.add("paper φ with R = r", g.phi_r, "-", vs(row->phi));
  r.add("paper β = d_p/(2R_cyl)", g.beta, "-", "0.04");
}

void CouplingModule::report(Report& r) const {
  const dem::ParticleModule& pm = *pm_;
  const fluid::GridView g = port_->grid();
  const double d = pm.config().max_radius > 0 ? 2 * pm.config().max_radius : 10e-6;
  const double rho_p = pm.density();
  r.add("coupling", c_.two_way ? 2 : 1, "-", c_.two_way ? "two-way" : "one-way");
  r.add("drag closure", double(int(c_.drag)), "-", to_string(c_.drag));
  const double tau_p = rho_p * d * d / (18 * mu_);
  r.add("particle relaxation time τp", tau_p, "s", "ρp d²/(18μ)");
  r.add("fluid step / τp", dt_ / tau_p, "-", "drag integrated exactly: any value is stable");
  {
    const std::string what =
        frozen_fluid()
            ? std::string("the fluid is frozen: the drag is refreshed once per loop step")
        : interval_sums()
            ? std::string(
                  "a live fluid: node fields, drag and exchange once per interval; the "
                  "implicit term's momentum returned from the fluid's velocity sums")
        : !c_.drag_per_fluid_step
            ? std::string("1: a live fluid with drag_update = \"sub_step\"")
            : std::string("a live fluid: node fields, drag and exchange once per interval");
    r.add("coupling interval", double(interval_), "fluid steps",
          interval_given_ > 0 ? fmt::format("coupling.interval ({})", what)
          : frozen_fluid() || c_.drag_per_fluid_step
              ? (u_max_ > 0 ? fmt::format("auto: largest with U_max·interval·Δt ≤ {:g} Δx (U_max = "
                                          "{:.4g} m/s){}: a particle moves ≤ {:.3g} Δx between "
                                          "refreshes; {}",
                                          interval_displacement(), u_max_,
                                          c_.two_way ? fmt::format(" and interval·Δt ≤ τp/2 = "
                                                                   "{:.3g} s (two-way)",
                                                                   0.5 * tau_p_bound())
                                                     : std::string{},
                                          u_max_ * double(interval_) * dt_ / dx_, what)
                            : fmt::format("auto: no analytic flow speed, 1; {}", what))
              : what);
  }
  // flow scale: the developed profile at the centre of the section (choose_interval's)
  const double U = u_max_;
  if (U > 0) {
    const double Lref = geom_.shape == scene::Shape::kPipe ? 2 * geom_.radius : geom_.height();
    r.add("Stokes number", tau_p * U / Lref, "-", "τp U_max / (H or 2R)");
    r.add("particle Reynolds number (bound)", rho_f_ * d * U / mu_, "-", "ρ_f d U_max/μ");
    if (paper_case_ != "none") report_paper_groups(r, U, d);
  }
  const double sigma = filter_sigma(c_.kernel, c_.passes);
  r.add("kernel width σ", sigma, "dx",
        fmt::format("{} kernel, {} filter passes", c_.kernel == Kernel::kHat ? "hat" : "peskin4",
                    c_.passes));
  r.add("kernel width σ / d_p", sigma * dx_ / d, "-");
  r.add("d_p / dx", d / dx_, "-");
  if (c_.two_way) {
    // coupling number of one particle at the kernel's peak weight (dilute), physics.md §5.8
    const double K = 3 * kPi * mu_ * d;
    double w0 = 1;
    for (int a = 0; a < g.dim; ++a) w0 *= kernel_1d(c_.kernel, 0.0);
    const double beta = K * w0 / (dx_ * dx_ * dx_);
    const double cn = beta * dt_ / rho_f_;
    r.add("coupling number (one particle)", cn, "-", "β·Δt/(ρ_f ε), Stokes drag, kernel peak");
    if (c_.explicit_exchange && cn > 1)
      r.refuse("coupling.exchange",
               fmt::format("explicit exchange with coupling number {:.3g} > 1 is unstable: use "
                           "exchange = \"semi_implicit\" or widen the kernel (filter_passes)",
                           cn));
    else if (c_.explicit_exchange && cn > 0.5)
      r.warn("coupling.exchange",
             fmt::format("explicit exchange with coupling number {:.3g} > 0.5 is close to its "
                         "stability limit (1); dense regions raise it further",
                         cn));
    if (c_.self_correction) {
      const double KM = K * c_.mobility_factor / (mu_ * sigma * dx_);
      r.add("self-induced velocity correction 1/(1 − K M)", 1 / (1 - KM), "-",
            "physics.md §5.9, Stokes drag");
      if (KM >= 0.9)
        r.warn("coupling.filter_passes",
               fmt::format("the kernel (σ = {:.3g} dx) is too narrow for the self-induced "
                           "velocity correction (K·M = {:.2f}); widen it",
                           sigma, KM));
    }
  }
}

}  // namespace

std::unique_ptr<scene::Module> make_module(const scene::Deck& deck, const scene::Geometry& geom) {
  return std::make_unique<CouplingModule>(deck, geom);
}

}  // namespace lbdem::coupling
