// The fluid module: deck → lattice-unit setup → FluidSolver; derived numbers and refusals for
// `lbdem check`, frames, series, watchdog and results against analytic solutions.
#include "lbdem/fluid/fluid_module.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lbdem/core/error.hpp"
#include "lbdem/core/units.hpp"
#include "lbdem/fluid/analytic.hpp"
#include "lbdem/fluid/fluid_port.hpp"
#include "lbdem/fluid/fluid_solver.hpp"
#include "lbdem/fluid/inspect.hpp"
#include "lbdem/io/state.hpp"
#include "lbdem/io/vtk_writers.hpp"
#include "lbdem/lattice/d2q9.hpp"
#include "lbdem/lattice/d3q19.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/geometry.hpp"

namespace lbdem::fluid {
namespace {

using scene::Shape;
constexpr double kCs2 = 1.0 / 3.0;

enum class Reference { kNone, kPoiseuille, kHagen, kDuct, kBrinkman, kTaylorGreen };
enum class Initial { kRest, kDeveloped, kTaylorGreen };

/// Everything derived from the deck before any allocation (so `check` is free).
struct Config {
  // SI inputs
  double rho_f = 1000, mu = 1e-3, nu = 1e-6, dx = 1, dt = 1, tau = 0.8, magic = 0.1875;
  bool bgk = false, single = false, interpolated = false, nontemporal = true;
  // lattice
  double nu_lu = 0.1;
  std::array<double, 3> G{0, 0, 0};
  bool force = false;
  bool open = false, developed_inlet = true;
  double u_in = 0, rho_out = 1;
  bool porous = false, band = false;
  double eps = 1, K = 0, F_eps = 0, band_lo = 0, band_hi = 0;  // band in Δx (node coordinate)
  Initial initial = Initial::kRest;
  double U0 = 0;
  Reference ref = Reference::kNone;
  double watchdog_rho = 0.1, watchdog_u = 0.3;
  // geometry in Δx
  std::array<int, 3> n{1, 1, 1};
  double H = 1, W = 1, R = 0;    ///< channel height / duct width / pipe radius
  double u_mean = 0, u_max = 0;  ///< expected (drive-derived), lattice
  double mean_per_G = 0;         ///< Ū/G of the developed profile (lattice); 0: unbounded
};

double sq(double v) {
  return v * v;
}

}  // namespace

template <class L>
class FluidModule final : public scene::Module, public FluidPort {
 public:
  FluidModule(const scene::Deck& d, const scene::Geometry& g) : geom_(g) {
    read(d);
    units_ = UnitConverter(c_.dx, c_.dt, c_.rho_f);
    // A grid no machine can hold (> 16 TiB) is refused by the memory estimate: `check` must
    // not allocate even its cross-section (a pipe of 10⁵ cells across: 10¹⁰ flags) first.
    if (memory_bytes() <= std::ldexp(1.0, 44))
      build_section();
    else
      fluid_nodes_ = Index(c_.n[0]) * c_.n[1] * c_.n[2];  // the box: an upper bound
  }

  std::string name() const override { return "fluid"; }
  scene::Role role() const override { return scene::Role::kFluid; }

  void initialize() override {
    // The box's fluid flags (the coupling's view): allocated here, not by the constructor, so
    // that `lbdem check` of a huge grid costs nothing.
    if (section_.empty()) build_section();
    box_fluid_.resize(std::size_t(c_.n[0]) * c_.n[1] * c_.n[2]);
    for (std::size_t b = 0; b < box_fluid_.size(); ++b) box_fluid_[b] = section_[b / c_.n[0]];
    SolverSetup s;
    s.n = c_.n;
    s.periodic = geom_.periodic;
    s.bgk = c_.bgk;
    s.tau = c_.tau;
    s.magic = c_.magic;
    s.G = c_.G;
    s.force = c_.force;
    s.open_x = c_.open;
    s.rho_out = c_.rho_out;
    s.nontemporal = c_.nontemporal;
    const int nx = c_.n[0], ny = c_.n[1], nz = c_.n[2];
    const Index nbox = Index(nx) * ny * nz;
    if (any_solid_) {
      s.solid.resize(nbox);
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
          for (int i = 0; i < nx; ++i)
            s.solid[i + Index(nx) * (j + Index(ny) * k)] = section_[j + ny * k] ? 0 : 1;
    }
    if (geom_.shape == Shape::kPipe && c_.interpolated) {
      const double R = c_.R, yc = c_.R, zc = c_.R;
      s.wall_q = [R, yc, zc](int, int j, int k, int dir) {
        const double q =
            analytic::pipe_link_q(j + 0.5 - yc, k + 0.5 - zc, L::c[dir][1], L::c[dir][2], R);
        return q > 0 ? std::min(q, 1.0) : 0.5;
      };
    }
    if (c_.porous) {
      s.eps.assign(nbox, 1.0);
      s.lin.assign(nbox, 0.0);
      s.quad.assign(nbox, 0.0);
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j) {
          const double y = j + 0.5;
          if (c_.band && (y < c_.band_lo || y > c_.band_hi)) continue;
          for (int i = 0; i < nx; ++i) {
            const Index b = i + Index(nx) * (j + Index(ny) * k);
            s.eps[b] = c_.eps;
            s.lin[b] = c_.eps * c_.nu_lu / c_.K;
            s.quad[b] = c_.eps * c_.F_eps / std::sqrt(c_.K);
          }
        }
    }
    if (c_.open) {
      s.inlet_u.assign(std::size_t(ny) * nz, {0, 0, 0});
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
          s.inlet_u[j + std::size_t(ny) * k][0] =
              c_.developed_inlet ? developed(j, k, c_.u_in) : (section_[j + ny * k] ? c_.u_in : 0);
    }
    if (want_exchange_) {
      exchange_ = std::make_shared<ExchangeFields>();
      exchange_->resize(nbox);
    }
    s.exchange = exchange_;
    solver_ =
        c_.single ? make_solver<L, float>(std::move(s)) : make_solver<L, double>(std::move(s));
    solver_->initialize(
        [this](int i, int j, int k, double& rho, double* u) { initial_state(i, j, k, rho, u); });
    mass0_ = solver_->mass();
    steps_ = 0;
  }

  double dt() const override { return c_.dt; }
  void set_dt(double dt_s) override {
    if (std::abs(dt_s - c_.dt) > 1e-9 * c_.dt)
      throw std::logic_error("the fluid step is fixed by tau, dx and the viscosity");
  }
  /// A loop step of several fluid steps (the coupling's interval over a live fluid): the fluid
  /// takes all of them in its step().
  void set_loop_dt(double dt_s) override {
    loop_steps_ = std::max<long>(1, std::lround(dt_s / c_.dt));
  }
  void step() override {
    if (frozen_) return;
    for (long k = 0; k < loop_steps_; ++k) solver_->step();
    steps_ += loop_steps_;
  }
  double cell_updates_per_step() const override {
    return frozen_ ? 0.0 : double(fluid_nodes_) * double(loop_steps_);
  }

  // FluidPort (the coupling's view)
  GridView grid() const override {
    GridView g;
    g.dim = L::D;
    g.n = c_.n;
    g.periodic = geom_.periodic;
    g.lo = geom_.lo;
    g.dx = c_.dx;
    g.dt = c_.dt;
    g.rho_f = c_.rho_f;
    g.mu = c_.mu;
    g.G = c_.G;
    g.fluid = box_fluid_.data();
    g.open_x = c_.open;
    return g;
  }
  void fields(std::vector<double>& rho, std::vector<double>& u) const override {
    solver_->macroscopic(rho, u);
  }
  void request_exchange() override { want_exchange_ = true; }
  ExchangeFields* exchange() override { return exchange_.get(); }
  std::array<double, 3> momentum() const override { return solver_->momentum(); }
  double mass() const override { return solver_->mass(); }
  void set_frozen(bool f) override { frozen_ = f; }
  bool frozen() const override { return frozen_; }
  void advance(long steps) override {
    for (long s = 0; s < steps; ++s) solver_->step();
    steps_ += steps;
  }
  bool analytic_velocity(const double xi[3], double u[3]) const override {
    u[0] = u[1] = u[2] = 0;
    if (c_.mean_per_G <= 0 && !c_.open) return false;
    if (geom_.shape == Shape::kBox) return false;
    u[0] = developed_at(xi[1], xi[2], c_.u_mean);
    return true;
  }
  double measured_pressure_drop(const std::vector<double>& rho) const override {
    return pressure_drop(rho) * units_.pressure();
  }
  double analytic_pressure_drop() const override { return analytic_dp() * units_.pressure(); }
  double memory_bytes() const override {
    if (solver_) return solver_->memory_bytes();
    const double nodes = double(c_.n[0] + 8) * (c_.n[1] + 2) * (L::D == 3 ? c_.n[2] + 2 : 1);
    const double per = c_.single ? 4.0 : 8.0;
    const double box = double(c_.n[0]) * c_.n[1] * c_.n[2];
    return 2.0 * L::Q * nodes * per + box * (1 + (c_.porous ? 24 : 0) + (want_exchange_ ? 40 : 0));
  }

  std::vector<std::string> write_frame(const std::filesystem::path& dir, long frame) override {
    std::vector<double> rho, u;
    solver_->macroscopic(rho, u);
    const Index nbox = Index(rho.size());
    io::ImageGrid grid;
    grid.nodes = {c_.n[0], c_.n[1], L::D == 3 ? c_.n[2] : 1};
    grid.origin = {0.5 * c_.dx, 0.5 * c_.dx, L::D == 3 ? 0.5 * c_.dx : 0.0};
    grid.spacing = c_.dx;
    auto array = [](const char* name, int comps) {
      io::DataArray a;
      a.name = name;
      a.components = comps;
      return a;
    };
    io::DataArray p = array("pressure", 1), vel = array("velocity", 3), den = array("density", 1),
                  sol = array("solid", 1);
    p.f64.resize(nbox);
    vel.f64.resize(3 * nbox);
    den.f64.resize(nbox);
    sol.i32.resize(nbox);
    const double cp = units_.pressure(), cu = units_.velocity();
    for (Index b = 0; b < nbox; ++b) {
      const bool fl = fluid_at(b);
      p.f64[b] = fl ? cp * kCs2 * (rho[b] / eps_at(b) - 1.0) : 0.0;
      for (int a = 0; a < 3; ++a) vel.f64[3 * b + a] = cu * u[3 * b + a];
      den.f64[b] = c_.rho_f * rho[b];
      sol.i32[b] = fl ? 0 : 1;
    }
    std::vector<io::DataArray> arrays{std::move(p), std::move(vel), std::move(den), std::move(sol)};
    if (c_.porous) {
      io::DataArray e = array("porosity", 1);
      e.f64.resize(nbox);
      for (Index b = 0; b < nbox; ++b) e.f64[b] = eps_at(b);
      arrays.push_back(std::move(e));
    }
    if (exchange_) {  // two-way coupling: ε and the force density the particles exert
      const ExchangeFields& x = *exchange_;
      io::DataArray e = array("fluid_fraction", 1), f = array("coupling_force", 3);
      e.f64.assign(x.eps.begin(), x.eps.end());
      f.f64.resize(3 * nbox);
      const double cf = units_.force_density();
      for (Index b = 0; b < nbox; ++b) {
        const double fb[3] = {x.fx[b], x.fy[b], x.fz[b]};
        for (int a = 0; a < 3; ++a) f.f64[3 * b + a] = cf * (fb[a] - x.kb[b] * u[3 * b + a]);
      }
      arrays.push_back(std::move(e));
      arrays.push_back(std::move(f));
    }
    const std::string file = fmt::format("fluid_{:06d}.vti", frame);
    io::write_vti(dir / file, grid, arrays);
    return {file};
  }

  void series(scene::NamedValues& out) const override {
    std::vector<double> rho, u;
    solver_->macroscopic(rho, u);
    const double dV = L::D == 3 ? c_.dx * c_.dx * c_.dx : c_.dx * c_.dx;
    double ke = 0, umax = 0, usum = 0;
    for (Index b = 0; b < Index(rho.size()); ++b) {
      if (!fluid_at(b)) continue;
      const double u2 = sq(u[3 * b]) + sq(u[3 * b + 1]) + sq(u[3 * b + 2]);
      ke += 0.5 * rho[b] * u2;
      umax = std::max(umax, std::sqrt(u2));
      usum += u[3 * b];
    }
    const double cu = units_.velocity();
    out.emplace_back("mass", solver_->mass() * c_.rho_f * dV);
    out.emplace_back("kinetic_energy", ke * c_.rho_f * dV * cu * cu);
    out.emplace_back("pressure_drop", pressure_drop(rho) * units_.pressure());
    out.emplace_back("max_velocity", umax * cu);
    out.emplace_back("mean_velocity", usum / double(fluid_nodes_) * cu);
  }

  void report(Report& r) const override;
  void check_health(long step) const override {
    const auto h = solver_->health(c_.watchdog_rho, c_.watchdog_u);
    if (h.ok) return;
    // A slow flow whose density left the bound in an open channel: the pressure drop itself
    // (δρ/ρ ∝ (τ − ½)² at a fixed Δx), where a larger τ makes it worse, not better.
    const bool compressible = c_.open && std::isfinite(h.rho) && std::isfinite(h.u) &&
                              h.u <= c_.watchdog_u && std::abs(h.rho - 1) > c_.watchdog_rho;
    const char* advice =
        compressible ? "the flow is slow but its pressure drop needs this density variation "
                       "(δρ/ρ ∝ (τ−½)²; lbdem check prints it and the largest τ for 1 %): lower "
                       "fluid.tau or shorten geometry.length"
                     : "lower the drive or raise fluid.tau / geometry.cells_across, or use "
                       "collision = \"trt\"";
    throw WatchdogError(fmt::format(
        "fluid unstable at step {}: node (i, j, k) = ({}, {}, {}) at x = {:.4g} m, y = {:.4g} m, "
        "z = {:.4g} m has density {:.6g} kg/m³ (ρ/ρ_f − 1 = {:.3g}, bound {:g}) and lattice "
        "speed {:.4g} (bound {:.3g}); {}",
        step, h.i, h.j, h.k, (h.i + 0.5) * c_.dx, (h.j + 0.5) * c_.dx,
        L::D == 3 ? (h.k + 0.5) * c_.dx : 0.0, h.rho * c_.rho_f, h.rho - 1, c_.watchdog_rho, h.u,
        c_.watchdog_u, advice));
  }
  void results(scene::NamedValues& out) const override;

  // Checkpoint: the populations (post-collision, in the one lattice's current storage), the
  // step counter, the frozen flag, the initial mass (results) and the exchange
  // fields the coupling wrote for the next sweep.
  void save(io::State& s) const override {
    std::vector<double> f;
    solver_->save_populations(f);
    s.put("fluid/f", std::move(f));
    s.put_scalar("fluid/steps", std::int64_t{steps_});
    s.put("fluid/frozen", std::vector<std::uint8_t>{frozen_});
    s.put_scalar("fluid/mass_initial", mass0_);
    if (exchange_) {
      const ExchangeFields& x = *exchange_;
      s.put("fluid/exchange/eps", x.eps);
      s.put("fluid/exchange/kb", x.kb);
      s.put("fluid/exchange/fx", x.fx);
      s.put("fluid/exchange/fy", x.fy);
      s.put("fluid/exchange/fz", x.fz);
      if (!x.usum[0].empty())
        for (int c = 0; c < 3; ++c) s.put(fmt::format("fluid/exchange/usum{}", c), x.usum[c]);
    }
  }
  void load(const io::State& s) override {
    const Index nbox = Index(c_.n[0]) * c_.n[1] * c_.n[2];
    solver_->load_populations(s.get<double>("fluid/f", std::size_t(L::Q) * std::size_t(nbox)));
    steps_ = s.integer("fluid/steps");
    frozen_ = s.get<std::uint8_t>("fluid/frozen", 1)[0] != 0;
    mass0_ = s.scalar("fluid/mass_initial");
    if (s.has("fluid/exchange/eps") != bool(exchange_))
      throw io::StateError(exchange_ ? "checkpoint has no two-way exchange fields (fluid/exchange)"
                                     : "checkpoint has two-way exchange fields, this deck none");
    if (exchange_) {
      ExchangeFields& x = *exchange_;
      const auto n = std::size_t(nbox);
      x.eps = s.get<double>("fluid/exchange/eps", n);
      x.kb = s.get<double>("fluid/exchange/kb", n);
      x.fx = s.get<double>("fluid/exchange/fx", n);
      x.fy = s.get<double>("fluid/exchange/fy", n);
      x.fz = s.get<double>("fluid/exchange/fz", n);
      for (int c = 0; c < 3; ++c) {
        const std::string key = fmt::format("fluid/exchange/usum{}", c);
        if (s.has(key))
          x.usum[c] = s.get<double>(key, n);
        else
          x.usum[c].clear();
      }
    }
  }

  // for tests (inspect.hpp)
  const Solver& solver() const { return *solver_; }

 private:
  void read(const scene::Deck& d);
  void build_section();
  double developed(int j, int k, double mean) const;
  /// The developed profile at node coordinates (y, z) = position/dx (lattice velocity).
  double developed_at(double y, double z, double mean) const;
  void initial_state(int i, int j, int k, double& rho, double* u) const;
  bool fluid_at(Index b) const {
    const Index jk = b / c_.n[0];
    return section_[jk] != 0;
  }
  double eps_at(Index b) const {
    if (!c_.porous) return 1.0;
    const Index j = (b / c_.n[0]) % c_.n[1];
    const double y = j + 0.5;
    if (c_.band && (y < c_.band_lo || y > c_.band_hi)) return 1.0;
    return c_.eps;
  }
  /// Measurement planes (physics.md §2.6): at least 3 nodes inside the ends.
  std::pair<int, int> planes() const {
    const int i1 = std::max(3, c_.n[0] / 8);
    return {i1, c_.n[0] - 1 - i1};
  }
  /// Δp between the planes, scaled to the geometry length (lattice).
  double pressure_drop(const std::vector<double>& rho) const;
  double analytic_dp() const {  // lattice, over the geometry length, ρ0 = 1
    return c_.mean_per_G > 0 ? c_.u_mean / c_.mean_per_G * c_.n[0] : 0.0;
  }
  void reference_velocity(int i, int j, int k, double t, double* u) const;

  scene::Geometry geom_;
  Config c_;
  UnitConverter units_;
  std::vector<std::uint8_t> section_;  ///< fluid flag per (j, k)
  bool any_solid_ = false;
  Index fluid_nodes_ = 0;
  std::vector<std::uint8_t> box_fluid_;  ///< fluid flag per box node (the coupling's view)
  std::shared_ptr<ExchangeFields> exchange_;
  bool frozen_ = false, want_exchange_ = false;
  long loop_steps_ = 1;  ///< fluid steps per loop step (set_loop_dt)
  std::unique_ptr<Solver> solver_;
  double mass0_ = 0;
  long steps_ = 0;
};

// ------------------------------------------------------------------ deck → config

template <class L>
void FluidModule<L>::read(const scene::Deck& d) {
  Config& c = c_;
  c.rho_f = d.real("fluid.density");
  c.mu = d.real("fluid.viscosity");
  c.nu = c.mu / c.rho_f;
  c.tau = d.real("fluid.tau");
  c.magic = d.real("fluid.trt_magic");
  c.bgk = d.string("fluid.collision") == "bgk";
  c.single = d.string("fluid.precision") == "single";
  c.interpolated = d.string("fluid.walls") == "interpolated";
  c.nontemporal = d.boolean("fluid.streaming_stores");
  c.dx = geom_.dx;
  c.nu_lu = kCs2 * (c.tau - 0.5);
  // dt = (τ − ½) dx²/(3ν) (physics.md §1.2); kept positive so a refused deck still reports
  c.dt = std::max(c.tau - 0.5, 1e-6) * c.dx * c.dx / (3 * c.nu);
  const double cf = c.rho_f * c.dx / (c.dt * c.dt);  // force density factor
  c.n = {geom_.cells[0], geom_.cells[1], L::D == 3 ? geom_.cells[2] : 1};
  c.H = c.n[1];
  c.W = c.n[2];
  c.R = geom_.shape == Shape::kPipe ? geom_.radius / c.dx : 0.0;
  if (d.has_value("fluid.body_force")) {
    const auto& f = d.reals("fluid.body_force");
    if (int(f.size()) != L::D)
      d.fail("fluid.body_force",
             fmt::format("has {} components; a {}D deck needs {}", f.size(), L::D, L::D));
    for (int a = 0; a < L::D; ++a) c.G[a] = f[a] / cf;  // lattice acceleration = force density
    c.force = c.G[0] != 0 || c.G[1] != 0 || c.G[2] != 0;
  }
  c.open = d.has("fluid.inlet");
  if (c.open) {
    if (geom_.periodic[0])
      d.fail("fluid.inlet", "an inlet needs open x ends: remove \"x\" from geometry.periodic");
    if (geom_.shape == Shape::kBox)
      d.fail("fluid.inlet", "inlets are for channel, duct and pipe shapes, not box");
    if (c.n[0] < 4)  // the solver's open ends need four nodes along x
      d.fail("geometry.length",
             fmt::format("{} node(s) along x; an inlet and outlet need at least 4: lengthen it "
                         "or raise geometry.cells_across",
                         c.n[0]));
    c.u_in = d.real("fluid.inlet.velocity") * c.dt / c.dx;
    c.developed_inlet = d.string("fluid.inlet.profile") == "developed";
    const double p_lu = d.real("fluid.outlet.pressure") / (c.rho_f * c.dx * c.dx / (c.dt * c.dt));
    c.rho_out = 1 + p_lu / kCs2;
  } else if (!geom_.periodic[0] && geom_.shape != Shape::kBox) {
    d.fail("geometry.periodic",
           "the x ends of a channel/duct/pipe must be periodic ([\"x\"]) or open ([fluid.inlet])");
  }
  if (d.given("fluid.outlet.pressure") && !c.open)
    d.fail("fluid.outlet.pressure", "an outlet pressure needs a [fluid.inlet] table");
  c.porous = d.has("porosity");
  if (c.porous) {
    c.eps = d.real("porosity.fraction");
    const bool has_k = d.has_value("porosity.permeability");
    const bool has_d = d.has_value("porosity.grain_diameter");
    if (has_k == has_d)
      d.fail(has_k ? "porosity.grain_diameter" : "porosity.permeability",
             "give exactly one of porosity.permeability and porosity.grain_diameter");
    double K_si = 0;
    if (has_k)
      K_si = d.real("porosity.permeability");
    else {
      const double dp = d.real("porosity.grain_diameter");
      if (c.eps >= 1) d.fail("porosity.fraction", "Ergun needs ε < 1");
      K_si = std::pow(c.eps, 3) * dp * dp / (150 * sq(1 - c.eps));
    }
    c.K = K_si / (c.dx * c.dx);
    c.F_eps = d.has_value("porosity.forchheimer") ? d.real("porosity.forchheimer")
              : has_d                             ? 1.75 / std::sqrt(150 * std::pow(c.eps, 3))
                                                  : 0.0;
    c.band = d.string("porosity.region") == "band";
    if (c.band) {
      if (!d.has_value("porosity.band"))
        d.fail("porosity.region", "region = band needs porosity.band");
      c.band_lo = d.reals("porosity.band")[0] / c.dx;
      c.band_hi = d.reals("porosity.band")[1] / c.dx;
      if (c.band_hi <= c.band_lo) d.fail("porosity.band", "needs y_lo < y_hi");
    }
    if (c.open) d.fail("porosity", "a porous region with open ends is not supported yet");
  }
  const std::string init = d.string("fluid.initial");
  c.initial = init == "developed"      ? Initial::kDeveloped
              : init == "taylor_green" ? Initial::kTaylorGreen
                                       : Initial::kRest;
  c.U0 = d.real("fluid.initial_velocity") * c.dt / c.dx;
  if (c.initial == Initial::kTaylorGreen) {
    if (L::D != 2 || !geom_.periodic[0] || !geom_.periodic[1] || c.n[0] != c.n[1])
      d.fail("fluid.initial", "taylor_green needs a 2D square box periodic in x and y");
  }
  c.watchdog_rho = d.real("fluid.watchdog_density");
  c.watchdog_u = d.real("fluid.watchdog_mach") * std::sqrt(kCs2);

  // expected velocities (lattice): mean and max of the developed flow of the drive
  const double nu = c.nu_lu;
  if (geom_.shape == Shape::kPipe)
    c.mean_per_G = c.R * c.R / (8 * nu);
  else if (geom_.shape == Shape::kDuct)
    c.mean_per_G = analytic::duct_mean(c.H / 2, c.W / 2, 1, nu);
  else if (geom_.shape == Shape::kChannel)
    c.mean_per_G = c.H * c.H / (12 * nu);
  if (c.porous && !c.band) {
    // uniform porous channel: Brinkman mean, bounded by Darcy GK/ν
    const double r = std::sqrt(c.eps / c.K), h = c.H / 2;
    c.mean_per_G = c.eps * c.K / (c.eps * nu) * (1 - std::tanh(r * h) / (r * h));
  }
  double shape_max = geom_.shape == Shape::kPipe ? 2.0 : geom_.shape == Shape::kDuct ? 2.1 : 1.5;
  if (c.porous && !c.band) shape_max = 1.5;
  if (c.open)
    c.u_mean = c.u_in;
  else if (c.force && c.mean_per_G > 0)
    c.u_mean = (c.porous ? 1.0 : 1.0) * c.G[0] * c.mean_per_G;
  c.u_max = std::max(c.u_mean * shape_max, c.U0);
  if (c.force && c.mean_per_G == 0 && !c.porous) {
    // fully periodic box: no wall stops the flow; bound by the run time instead
    c.u_max = std::max(c.u_max, 0.0);
  }
  // analytic reference
  const std::string ref = d.string("fluid.reference");
  auto pick_auto = [&]() {
    if (c.initial == Initial::kTaylorGreen) return Reference::kTaylorGreen;
    if (!c.open && !c.force) return Reference::kNone;
    if (c.porous) return c.band ? Reference::kNone : Reference::kBrinkman;
    switch (geom_.shape) {
      case Shape::kChannel:
        return Reference::kPoiseuille;
      case Shape::kPipe:
        return Reference::kHagen;
      case Shape::kDuct:
        return Reference::kDuct;
      default:
        return Reference::kNone;
    }
  };
  c.ref = ref == "auto"               ? pick_auto()
          : ref == "poiseuille"       ? Reference::kPoiseuille
          : ref == "hagen_poiseuille" ? Reference::kHagen
          : ref == "duct"             ? Reference::kDuct
          : ref == "brinkman"         ? Reference::kBrinkman
          : ref == "taylor_green"     ? Reference::kTaylorGreen
                                      : Reference::kNone;
  auto need = [&](bool ok, const char* what) {
    if (!ok) d.fail("fluid.reference", fmt::format("\"{}\" needs {}", ref, what));
  };
  if (c.ref == Reference::kPoiseuille)
    need(geom_.shape == Shape::kChannel && !c.porous, "a channel without porosity");
  if (c.ref == Reference::kHagen) need(geom_.shape == Shape::kPipe, "shape = \"pipe\"");
  if (c.ref == Reference::kDuct) need(geom_.shape == Shape::kDuct, "shape = \"duct\"");
  if (c.ref == Reference::kBrinkman)
    need(geom_.shape == Shape::kChannel && c.porous && !c.band,
         "a channel with uniform [porosity]");
  if (c.ref == Reference::kTaylorGreen)
    need(c.initial == Initial::kTaylorGreen, "initial = \"taylor_green\"");
  if (c.initial == Initial::kDeveloped && !c.open && !c.force)
    d.fail("fluid.initial", "developed needs a drive: fluid.body_force or [fluid.inlet]");
}

template <class L>
void FluidModule<L>::build_section() {
  const int ny = c_.n[1], nz = c_.n[2];
  section_.assign(std::size_t(ny) * nz, 1);
  if (geom_.shape == Shape::kPipe) {
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j) {
        const double y = j + 0.5 - c_.R, z = k + 0.5 - c_.R;
        section_[j + std::size_t(ny) * k] = y * y + z * z < c_.R * c_.R ? 1 : 0;
      }
  }
  Index n = 0;
  for (auto s : section_) n += s;
  any_solid_ = n != Index(section_.size());
  fluid_nodes_ = n * c_.n[0];
}

template <class L>
double FluidModule<L>::developed(int j, int k, double mean) const {
  return developed_at(j + 0.5, k + 0.5, mean);
}

template <class L>
double FluidModule<L>::developed_at(double y, double z, double mean) const {
  switch (geom_.shape) {
    case Shape::kPipe: {
      const double r2 = sq(y - c_.R) + sq(z - c_.R);
      return r2 < c_.R * c_.R ? 2 * mean * (1 - r2 / (c_.R * c_.R)) : 0.0;
    }
    case Shape::kDuct: {
      const double a = c_.H / 2, b = c_.W / 2;
      return mean * analytic::duct(y - a, z - b, a, b, 1, 1) / analytic::duct_mean(a, b, 1, 1);
    }
    default:
      if (c_.porous && !c_.band)
        return analytic::brinkman(y, c_.H, c_.G[0], c_.nu_lu, c_.eps, c_.K);
      return 6 * mean * y * (c_.H - y) / (c_.H * c_.H);
  }
}

template <class L>
void FluidModule<L>::initial_state(int i, int j, int k, double& rho, double* u) const {
  rho = 1;
  u[0] = u[1] = u[2] = 0;
  if (c_.open) {  // linear pressure of the developed flow (skips the acoustic transient)
    const double x_out = c_.n[0] - 0.5;
    rho = c_.rho_out + analytic_dp() / kCs2 * (x_out - (i + 0.5)) / c_.n[0];
  }
  if (c_.initial == Initial::kDeveloped) u[0] = developed(j, k, c_.u_mean);
  if (c_.initial == Initial::kTaylorGreen) {
    const double kk = 2 * kPi / c_.n[0];
    analytic::taylor_green(i + 0.5, j + 0.5, 0, c_.U0, kk, c_.nu_lu, u[0], u[1]);
    rho = 1 + analytic::taylor_green_pressure(i + 0.5, j + 0.5, 0, c_.U0, kk, c_.nu_lu) / kCs2;
  }
}

template <class L>
double FluidModule<L>::pressure_drop(const std::vector<double>& rho) const {
  const auto [i1, i2] = planes();
  if (i2 <= i1) return 0;
  auto mean_p = [&](int i) {
    double s = 0;
    Index cnt = 0;
    for (int k = 0; k < c_.n[2]; ++k)
      for (int j = 0; j < c_.n[1]; ++j) {
        const Index b = i + Index(c_.n[0]) * (j + Index(c_.n[1]) * k);
        if (!fluid_at(b)) continue;
        s += kCs2 * (rho[b] / eps_at(b) - 1);
        ++cnt;
      }
    return cnt ? s / double(cnt) : 0.0;
  };
  return (mean_p(i1) - mean_p(i2)) * c_.n[0] / double(i2 - i1);
}

template <class L>
void FluidModule<L>::reference_velocity(int i, int j, int k, double t, double* u) const {
  u[0] = u[1] = u[2] = 0;
  switch (c_.ref) {
    case Reference::kTaylorGreen:
      analytic::taylor_green(i + 0.5, j + 0.5, t, c_.U0, 2 * kPi / c_.n[0], c_.nu_lu, u[0], u[1]);
      return;
    case Reference::kNone:
      return;
    default:
      u[0] = developed(j, k, c_.u_mean);
      return;
  }
}

template <class L>
void FluidModule<L>::results(scene::NamedValues& out) const {
  std::vector<double> rho, u;
  solver_->macroscopic(rho, u);
  out.emplace_back("mass_drift", std::abs(solver_->mass() - mass0_) / mass0_);
  out.emplace_back("steps", double(steps_));
  // The analytic answer is that of the fluid alone: a two-way run's particles change the flow,
  // so its errors against it would be no error of the solver (reported only where it applies).
  if (c_.ref == Reference::kNone || exchange_) return;
  const auto [i1, i2] = planes();
  const int lo = c_.open ? i1 : 0, hi = c_.open ? i2 : c_.n[0] - 1;
  double num = 0, den = 0, emax = 0, umax = 0, flux = 0, flux_ref = 0;
  for (int k = 0; k < c_.n[2]; ++k)
    for (int j = 0; j < c_.n[1]; ++j)
      for (int i = lo; i <= hi; ++i) {
        const Index b = i + Index(c_.n[0]) * (j + Index(c_.n[1]) * k);
        if (!fluid_at(b)) continue;
        double ur[3];
        reference_velocity(i, j, k, double(steps_), ur);
        const double e2 =
            sq(u[3 * b] - ur[0]) + sq(u[3 * b + 1] - ur[1]) + sq(u[3 * b + 2] - ur[2]);
        const double r2 = sq(ur[0]) + sq(ur[1]) + sq(ur[2]);
        num += e2;
        den += r2;
        emax = std::max(emax, std::sqrt(e2));
        umax = std::max(umax, std::sqrt(r2));
        flux += u[3 * b];
        flux_ref += ur[0];
      }
  out.emplace_back("l2_error", den > 0 ? std::sqrt(num / den) : 0.0);
  out.emplace_back("linf_error", umax > 0 ? emax / umax : 0.0);
  if (c_.ref != Reference::kTaylorGreen && flux_ref != 0)
    out.emplace_back("flux_error", std::abs(flux - flux_ref) / std::abs(flux_ref));
  if (c_.open) {
    const double dp = pressure_drop(rho), dpa = analytic_dp();
    out.emplace_back("dp", dp * units_.pressure());
    out.emplace_back("dp_analytic", dpa * units_.pressure());
    out.emplace_back("dp_error", std::abs(dp - dpa) / dpa);
  }
}

// ------------------------------------------------------------------ check

template <class L>
void FluidModule<L>::report(Report& r) const {
  const Config& c = c_;
  r.add("lattice", L::Q, "-", L::name);
  r.add("fluid nodes x", c.n[0], "-");
  r.add("fluid nodes y", c.n[1], "-");
  if (L::D == 3) r.add("fluid nodes z", c.n[2], "-");
  r.add("fluid nodes (wet)", double(fluid_nodes_), "-");
  r.add("dx", c.dx, "m");
  r.add("dt (fluid)", c.dt, "s", "(τ−½)·dx²/(3ν)");
  r.add("tau", c.tau, "-", c.bgk ? "BGK" : "TRT τ⁺");
  if (!c.bgk && c.tau > 0.5)
    r.add("tau minus", 0.5 + c.magic / (c.tau - 0.5), "-", "TRT τ⁻ from Λ");
  r.add("nu (lattice)", c.nu_lu, "-");
  r.add("u_max (lattice)", c.u_max, "-", "expected maximum of the developed flow");
  r.add("u_max", c.u_max * c.dx / c.dt, "m/s");
  const double mach = c.u_max / std::sqrt(kCs2);
  r.add("lattice Mach", mach, "-", "u_max/c_s");
  if (c.u_mean > 0) {
    r.add("u_mean", c.u_mean * c.dx / c.dt, "m/s");
    if (geom_.shape == Shape::kPipe) {
      r.add("Re (diameter)", c.u_mean * 2 * c.R / c.nu_lu, "-", "ρ Ū D/μ");
      r.add("Re (radius)", c.u_mean * c.R / c.nu_lu, "-", "ρ Ū R/μ (paper's convention)");
    } else {
      r.add("Re (height)", c.u_mean * c.H / c.nu_lu, "-", "ρ Ū H/μ");
      r.add("Re (half height)", c.u_mean * c.H / 2 / c.nu_lu, "-", "ρ Ū (H/2)/μ");
    }
  }
  if (c.open && c.mean_per_G > 0) {
    const double drho = analytic_dp() / kCs2;  // Δp/(ρ c_s²), physics.md §1.2
    r.add("density variation", drho, "-", "Δp/(ρ c_s²) carried by the pressure drop");
    r.add("pressure drop (analytic)", analytic_dp() * units_.pressure(), "Pa");
    // τ as a numerical parameter (docs/coupling.md, "τ: error against cost"): at a fixed Δx
    // the density variation that carries Δp grows as (τ − ½)², and the warning below is at
    // 1 %; the largest τ within it (on the paper's pipe the Δp then rose by ≈ 0.6 δρ/ρ,
    // tools/tau_study.py; on a short pipe its error did not follow δρ):
    if (drho > 0 && c.tau > 0.5) {
      const double tau_max = 0.5 + (c.tau - 0.5) * std::sqrt(0.01 / drho);
      r.add("largest tau for δρ/ρ ≤ 1 %", tau_max, "-",
            fmt::format("δρ ∝ (τ−½)²; {:.2g}× this τ's fluid steps",
                        (c.tau - 0.5) / (tau_max - 0.5)));
    }
    // The developed flow carries ρ from rho_out at the outlet to rho_out + δρ at the inlet:
    // beyond the watchdog's bound the run would be stopped at its first check.
    const double dev = std::max(std::abs(c.rho_out + drho - 1), std::abs(c.rho_out - 1));
    if (dev > c.watchdog_rho)
      r.refuse("fluid.tau",
               fmt::format("the pressure drop needs a density variation of {:.3g} % (ρ/ρ_f − 1 "
                           "up to {:.3g} at the inlet), beyond fluid.watchdog_density = {:g}: "
                           "the watchdog would stop the run; lower fluid.tau (δρ/ρ ∝ (τ−½)²), "
                           "shorten geometry.length or raise geometry.cells_across",
                           100 * drho, dev, c.watchdog_rho));
    else if (drho > 0.01)
      r.warn("fluid.tau",
             fmt::format("the pressure drop needs a density variation of {:.2g} % (> 1 %): the "
                         "flow is too compressible; lower fluid.tau (δρ/ρ ∝ (τ−½)²) or shorten "
                         "geometry.length",
                         100 * drho));
  }
  if (c.force) r.add("body acceleration (lattice)", c.G[0], "-");
  if (c.porous) {
    r.add("porosity", c.eps, "-");
    r.add("permeability (lattice)", c.K, "-", "K/dx²");
    r.add("Darcy number", c.K / (c.H * c.H), "-", "K/H²");
    r.add("Darcy coefficient εν/K (lattice)", c.eps * c.nu_lu / c.K, "-",
          "implicit: stable for any value");
  }
  r.add("fluid memory", memory_bytes(), "B", c.single ? "single-precision populations" : "");
  // stability (physics.md §1.2, §2.7; issue item 8)
  if (c.tau <= 0.5)
    r.refuse("fluid.tau",
             fmt::format("tau = {:g} <= 0.5 gives zero or negative viscosity (ν = c_s²(τ−½)): "
                         "set fluid.tau above 0.5 (0.6–0.8 recommended)",
                         c.tau));
  else if (c.bgk && c.tau < 0.51)
    r.warn("fluid.collision",
           fmt::format("BGK at tau = {:g} < 0.51 is close to its stability limit: use "
                       "collision = \"trt\" (stable at low τ) or raise fluid.tau",
                       c.tau));
  const std::string drive = c.open                               ? "fluid.inlet.velocity"
                            : c.initial == Initial::kTaylorGreen ? "fluid.initial_velocity"
                                                                 : "fluid.body_force";
  if (mach > 0.3)
    r.refuse(drive,
             fmt::format("lattice Mach number {:.3g} (u_max = {:.3g} m/s = {:.3g} lattice) is "
                         "above 0.3: the solver would be inaccurate or unstable; lower "
                         "fluid.tau (dt ∝ τ−½), raise geometry.cells_across, or lower the "
                         "velocity/drive",
                         mach, c.u_max * c.dx / c.dt, c.u_max));
  else if (mach > 0.1)
    r.warn(drive, fmt::format("lattice Mach number {:.3g} is above 0.1 (compressibility error "
                              "~Ma²): lower fluid.tau or raise geometry.cells_across",
                              mach));
  if (c.porous && c.F_eps > 0 && c.ref == Reference::kBrinkman)
    r.warn("porosity.forchheimer", "the Brinkman reference ignores the Forchheimer term");
}

// ------------------------------------------------------------------ entry points

std::unique_ptr<scene::Module> make_module(const scene::Deck& deck, const scene::Geometry& geom) {
  if (geom.dimension == 2) return std::make_unique<FluidModule<lattice::D2Q9>>(deck, geom);
  return std::make_unique<FluidModule<lattice::D3Q19>>(deck, geom);
}

const Solver* solver_of(const scene::Module& m) {
  if (auto* f = dynamic_cast<const FluidModule<lattice::D2Q9>*>(&m)) return &f->solver();
  if (auto* f = dynamic_cast<const FluidModule<lattice::D3Q19>*>(&m)) return &f->solver();
  return nullptr;
}

}  // namespace lbdem::fluid
