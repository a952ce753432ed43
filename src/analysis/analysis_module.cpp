// The analysis module (physics.md §7; docs/analysis.md): after the fluid step of every analysis
// step it numbers the particles by id, finds the aggregates (union-find over the active
// contacts), counts plane crossings, accumulates the velocity profiles and reads the pressure
// drop; it keeps every CSV row it has produced as text and rewrites its tables atomically at
// every frame and at the end. It only reads the other modules.
//
// Reads: ParticleStore x, y, z, vx, m, id, flags (kFrozen), wall_hist[].active;
// DemSolver::active_contacts(); FluidPort fields(), grid(), exchange()->eps,
// measured_pressure_drop(), analytic_pressure_drop(), frozen().
#include "lbdem/analysis/analysis_module.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "lbdem/analysis/kernels/aggregates.hpp"
#include "lbdem/analysis/kernels/crossings.hpp"
#include "lbdem/analysis/kernels/profile_bins.hpp"
#include "lbdem/analysis/kernels/union_find.hpp"
#include "lbdem/dem/particle_module.hpp"
#include "lbdem/io/atomic_file.hpp"
#include "lbdem/io/state.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/geometry.hpp"
#if LBDEM_WITH_FLUID
#include "lbdem/fluid/fluid_port.hpp"
#endif

namespace lbdem::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Shortest text that reads back to the same double (as series.csv writes numbers).
void put(std::string& out, double v) {
  if (std::isnan(v)) {  // one spelling (0/0 is "-nan" to to_chars)
    out += "nan";
    return;
  }
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}
template <class... T>
std::string row(const T&... v) {
  std::string s;
  bool first = true;
  ((s += first ? "" : ",", first = false, put(s, v)), ...);
  return s + '\n';
}

struct Config {
  double every = 0, start = 0, t0 = 0, t1 = kInf;
  std::vector<double> planes_w;  ///< in units of W
  int classes = 20, bins = 40;
  bool radial = false;
  bool events = false;  ///< crossing_events.csv
  double fluid_at_w = 6;
  double reference = 0;   ///< deck reference_count; 0: none
  double ideal = 0;       ///< φV/V_p of [particles.inject]; 0: no injection
  double inlet_u = kNaN;  ///< m/s, fluid.inlet.velocity
};

/// Per-bin quantities of the fluid profile: Σ u_x, Σ ε u_x, Σ ε (m/s, -).
constexpr int kFluidValues = 3;

class AnalysisModule final : public scene::Module {
 public:
  AnalysisModule(const scene::Deck& d, const scene::Geometry& g) : geom_(g) { read(d); }

  std::string name() const override { return "analysis"; }
  scene::Role role() const override { return scene::Role::kAnalysis; }
  void connect(const std::vector<scene::Module*>& all) override;
  void initialize() override;
  double dt() const override { return c_.every > 0 ? c_.every : dt_loop_; }
  void set_loop_dt(double dt_s) override { loop_dt_given_ = dt_s; }
  void set_dt(double) override {}
  void step() override {
    ++step_;
    const double t = double(step_) * dt_loop_;
    if (c_.every > 0 && t < next_ * (1 - 1e-12)) return;
    sample(t);
    if (c_.every > 0)
      while (next_ <= t * (1 + 1e-12)) next_ += c_.every;
  }
  std::vector<std::string> write_frame(const std::filesystem::path& dir, long) override {
    fluid_profile_rows(double(step_) * dt_loop_);
    write_tables(dir);
    return {};
  }
  void output_scheduled() override { fp_scheduled_ = fp_rows_.size(); }
  void set_output_dir(const std::filesystem::path& dir) override { out_dir_ = dir; }
  void finish() override {
    if (out_dir_.empty()) return;
    fluid_profile_rows(double(step_) * dt_loop_);
    write_tables(out_dir_);
  }
  void series(scene::NamedValues& out) const override {
    out.emplace_back("analysis_n_tot", double(n_tot_));
    out.emplace_back("analysis_aggregates", double(last_.aggregates));
    out.emplace_back("analysis_wall_aggregates", double(last_.wall_aggregates));
    out.emplace_back("analysis_largest", double(last_.largest_free));
  }
  void report(Report& r) const override;
  void check_health(long) const override {}
  void results(scene::NamedValues& out) const override;
  double memory_bytes() const override {
    const double per_row = 120;
    return per_row *
               double(agg_rows_.size() + dp_rows_.size() + fp_rows_.size() + ev_rows_.size()) +
           64.0 * double(id_.size());
  }
  std::string progress_note() const override {
    return fmt::format("N_tot={} agg={}", n_tot_, last_.aggregates);
  }
  void save(io::State& s) const override;
  void load(const io::State& s) override;

 private:
  void read(const scene::Deck& d);
  void sample(double t);
  void gather();
  bool fluid_present() const;
  /// The fluid's part of a sample: fields (or the frozen field's cached bins), U, Δp.
  void fluid_sample(double t, bool in_window);
  void fluid_profile_rows(double t);
  double normaliser() const {
    return c_.reference > 0 ? c_.reference : c_.ideal > 0 ? c_.ideal : n_start_;
  }
  std::string crossings_text() const;
  std::string profiles_text() const;
  /// crossing_events.csv rows of the crossings the last update counted at time t.
  void event_rows(double t);
  void write_tables(const std::filesystem::path& dir) const;

  // ---- setup
  scene::Geometry geom_;
  Config c_;
  double W_ = 1, L_ = 1;  ///< m, width and length
  std::vector<double> planes_;
  dem::ParticleModule* pm_ = nullptr;
  scene::Module* fluid_module_ = nullptr;
#if LBDEM_WITH_FLUID
  fluid::FluidPort* port_ = nullptr;
#endif
  bool two_way_ = false;  ///< the fluid has exchange fields (ε-weighted profile column)
  double dt_loop_ = 0;
  double loop_dt_given_ = 0;  ///< the scene's loop step (set_loop_dt), 0 until told
  double loop_dt() const {
    return loop_dt_given_ > 0 ? loop_dt_given_ : fluid_module_ ? fluid_module_->dt() : pm_->dt();
  }
  std::filesystem::path out_dir_;
  CrossingCounter counter_;
  ProfileBins pbins_;

  // ---- run state (checkpointed: save()/load())
  std::int64_t step_ = 0;  ///< loop steps done
  double next_ = 0;        ///< s, next analysis time (every > 0)
  std::vector<std::string> agg_rows_, dp_rows_, fp_rows_;
  std::vector<std::string> ev_rows_;  ///< crossing_events.csv (analysis.crossing_events)
  /// fp_rows_ written by scheduled frames (a checkpoint keeps these: the rows of a forced frame
  /// at a stop are not the uninterrupted run's)
  std::size_t fp_scheduled_ = 0;
  BinSums part_, flu_;  ///< window sums: particle v_x; fluid (kFluidValues)
  double U_ = kNaN, dp0_ = kNaN, n_start_ = kNaN, dp_analytic_ = kNaN;
  double ntot_sum_ = 0, dp_sum_ = 0;
  std::int64_t ntot_samples_ = 0, dp_samples_ = 0;
  double last_fp_time_ = -1;  ///< time of the last fluid_profile.csv block
  long long n_tot_ = 0;
  AggregateStats last_{};

  // ---- scratch (recomputed; not part of the state)
  std::vector<std::int64_t> slot_ids_, id_;
  std::vector<std::int32_t> order_, rank_of_, bucket_;
  std::vector<std::pair<std::int64_t, std::int32_t>> keys_;
  std::vector<double> x_, y_, z_, m_;
  std::vector<std::uint8_t> wall_;
  std::vector<std::array<std::int32_t, 2>> pairs_, edges_;
  UnionFind uf_;
  Aggregates agg_;
  std::vector<double> rho_, u_;
  BinSums step_flu_;  ///< this sample's fluid bins (kept while the fluid is frozen)
  double step_dp_ = kNaN, step_umean_ = kNaN;
  bool fluid_cached_ = false;
  double wall_particles_s_ = 0, wall_fluid_s_ = 0;  ///< s, the particle and fluid parts
  double timed_particles_ = 0, fluid_nodes_ = 0;
  long timed_samples_ = 0;
};

// ------------------------------------------------------------------ deck

void AnalysisModule::read(const scene::Deck& d) {
  if (!d.has("particles"))
    d.fail("analysis", "the analysis measures particles: the deck needs a [particles] table");
  c_.every = d.real("analysis.every");
  c_.start = d.real("analysis.start");
  c_.planes_w = d.reals("analysis.planes");
  c_.classes = static_cast<int>(d.integer("analysis.size_classes"));
  c_.bins = static_cast<int>(d.integer("analysis.profile_bins"));
  c_.radial = d.string("analysis.profile_mode") == "radial";
  c_.events = d.boolean("analysis.crossing_events");
  c_.fluid_at_w = d.real("analysis.fluid_profile_at");
  c_.t0 = c_.start;
  if (d.has_value("analysis.profile_window")) {
    const auto& w = d.reals("analysis.profile_window");
    if (!(w[1] > w[0]))
      d.fail("analysis.profile_window",
             fmt::format("[{:g}, {:g}] s is empty: give [t0, t1] with t1 > t0", w[0], w[1]));
    c_.t0 = w[0], c_.t1 = w[1];
  }
  W_ = geom_.extent(1);
  L_ = geom_.length();
  const double LW = L_ / W_;
  for (double p : c_.planes_w)
    if (p > LW * (1 + 1e-12))
      d.fail("analysis.planes",
             fmt::format("plane at x/W = {:g} is beyond the end of the domain, L/W = {:g} "
                         "(W = {:g} m, L = {:g} m)",
                         p, LW, W_, L_));
  if (c_.fluid_at_w > LW * (1 + 1e-12))
    d.fail(
        "analysis.fluid_profile_at",
        fmt::format("x/W = {:g} is beyond the end of the domain, L/W = {:g}", c_.fluid_at_w, LW));
  if (c_.radial && geom_.shape != scene::Shape::kPipe)
    d.fail("analysis.profile_mode",
           fmt::format("radial bins are for a pipe; this geometry is a {}: use \"slab\"",
                       scene::to_string(geom_.shape)));
  for (double p : c_.planes_w) planes_.push_back(geom_.lo[0] + p * W_);
  if (d.has_value("analysis.reference_count")) c_.reference = d.real("analysis.reference_count");
  // The ideal count φV/V_p of an injected suspension (physics.md §7; 2D: area fraction).
  if (d.has("particles.inject") && d.has_value("particles.inject.solid_fraction")) {
    const double phi = d.real("particles.inject.solid_fraction");
    const double dp = d.real("particles.diameter");
    const double V = geom_.dimension == 2                 ? L_ * W_
                     : geom_.shape == scene::Shape::kPipe ? kPi * geom_.radius * geom_.radius * L_
                                                          : L_ * W_ * geom_.extent(2);
    const double Vp = geom_.dimension == 2 ? kPi * dp * dp / 4 : kPi * dp * dp * dp / 6;
    c_.ideal = phi * V / Vp;
  }
  if (d.has("fluid.inlet") && d.has_value("fluid.inlet.velocity"))
    c_.inlet_u = d.real("fluid.inlet.velocity");
  pbins_.n = c_.bins;
  pbins_.lo = c_.radial ? 0.0 : geom_.lo[1];
  pbins_.hi = c_.radial ? geom_.radius : geom_.hi[1];
}

void AnalysisModule::connect(const std::vector<scene::Module*>& all) {
  for (scene::Module* m : all) {
    if (auto* p = dynamic_cast<dem::ParticleModule*>(m)) pm_ = p;
#if LBDEM_WITH_FLUID
    if (auto* f = dynamic_cast<fluid::FluidPort*>(m)) port_ = f, fluid_module_ = m;
#endif
  }
  if (!pm_) throw std::logic_error("analysis: the particle module is missing");
}

bool AnalysisModule::fluid_present() const {
#if LBDEM_WITH_FLUID
  return port_ != nullptr;
#else
  return false;
#endif
}

void AnalysisModule::initialize() {
  dt_loop_ = loop_dt();
  // An interval at or below the loop step is every loop step (report() says so); kept as an
  // interval it would not move the next analysis time (1e-20 s against t ~ 1 s).
  if (c_.every <= dt_loop_) c_.every = 0;
  CrossingConfig cc;
  cc.planes = planes_;
  cc.classes = c_.classes;
  cc.periodic = geom_.periodic[0];
  cc.lo = geom_.lo[0];
  cc.length = L_;
  counter_.configure(cc);
  part_.resize(c_.bins, 1);
  flu_.resize(c_.bins, kFluidValues);
  step_flu_.resize(c_.bins, kFluidValues);
#if LBDEM_WITH_FLUID
  two_way_ = port_ && port_->exchange() != nullptr;
  if (port_) dp_analytic_ = port_->analytic_pressure_drop();
#endif
  if (!std::isnan(c_.inlet_u)) U_ = c_.inlet_u;
  step_ = 0;
  next_ = 0;
  agg_rows_.clear(), dp_rows_.clear(), fp_rows_.clear(), ev_rows_.clear();
  fp_scheduled_ = 0;
  sample(0.0);
  if (c_.every > 0)
    while (next_ <= 0) next_ += c_.every;
}

// ------------------------------------------------------------------ one analysis step

void AnalysisModule::gather() {
  // The particles in ascending id order: the order of the last step is kept while the solver's
  // slots hold the same ids (no rebuild, insertion or removal since), else sorted again.
  const dem::DemSolver& s = pm_->solver();
  const dem::ParticleStore& p = s.particles();
  const std::size_t n = p.size();
  if (slot_ids_ != p.id) {
    slot_ids_ = p.id;
    order_.resize(n);
    rank_of_.resize(n);
    if (n > 0) {
      const auto [lo, hi] = std::minmax_element(p.id.begin(), p.id.end());
      const auto range = static_cast<std::uint64_t>(*hi - *lo) + 1;
      if (range <= 8 * static_cast<std::uint64_t>(n) + 1024) {
        // ids are dense enough (the usual case): bucket by id, O(n + range)
        bucket_.assign(range, -1);
        for (std::size_t i = 0; i < n; ++i)
          bucket_[static_cast<std::size_t>(p.id[i] - *lo)] = static_cast<std::int32_t>(i);
        std::size_t k = 0;
        for (const std::int32_t i : bucket_)
          if (i >= 0) order_[k++] = i;
      } else {  // sparse ids: sort (id, slot) keys
        keys_.resize(n);
        for (std::size_t i = 0; i < n; ++i) keys_[i] = {p.id[i], static_cast<std::int32_t>(i)};
        std::sort(keys_.begin(), keys_.end());
        for (std::size_t k = 0; k < n; ++k) order_[k] = keys_[k].second;
      }
    }
    for (std::size_t k = 0; k < n; ++k)
      rank_of_[static_cast<std::size_t>(order_[k])] = static_cast<std::int32_t>(k);
  }
  id_.resize(n), x_.resize(n), m_.resize(n), wall_.resize(n);
  if (c_.events) y_.resize(n), z_.resize(n);
  const int nw = p.n_walls;
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(order_[k]);
    id_[k] = p.id[i];
    x_[k] = p.x[i];
    m_[k] = p.m[i];
    if (c_.events) y_[k] = p.y[i], z_[k] = p.z[i];
    bool w = (p.flags[i] & dem::kFrozen) != 0;
    for (int q = 0; q < nw && !w; ++q)
      w = p.wall_hist[i * static_cast<std::size_t>(nw) + static_cast<std::size_t>(q)].active;
    wall_[k] = w ? 1 : 0;
  }
  s.active_contacts(pairs_);
  edges_.resize(pairs_.size());
  for (std::size_t e = 0; e < pairs_.size(); ++e)
    edges_[e] = {rank_of_[static_cast<std::size_t>(pairs_[e][0])],
                 rank_of_[static_cast<std::size_t>(pairs_[e][1])]};
}

void AnalysisModule::sample(double t) {
  const auto t0 = std::chrono::steady_clock::now();
  gather();
  const std::size_t n = id_.size();
  find_aggregates(n, edges_, wall_.data(), uf_, agg_);
  last_ = aggregate_stats(agg_);
  counter_.update(n, id_.data(), x_.data(), m_.data(), agg_, t >= c_.start * (1 - 1e-12));
  if (c_.events) event_rows(t);

  // N_tot: particles with lo ≤ x ≤ hi (periodic x: all of them), frozen included.
  const bool periodic = geom_.periodic[0];
  const double xlo = geom_.lo[0], xhi = geom_.hi[0];
  long long ntot = 0;
  for (std::size_t k = 0; k < n; ++k) ntot += (periodic || (x_[k] >= xlo && x_[k] <= xhi)) ? 1 : 0;
  n_tot_ = ntot;
  if (t >= c_.start * (1 - 1e-12) && std::isnan(n_start_)) n_start_ = double(ntot);
  const bool in_window = t >= c_.t0 * (1 - 1e-12) && t <= c_.t1 * (1 + 1e-12);
  if (in_window) ntot_sum_ += double(ntot), ++ntot_samples_;

  // Particle profile: v_x by cross-stream position, particles in [lo, hi] of x.
  if (in_window) {
    const dem::ParticleStore& p = pm_->solver().particles();
    const double yc = geom_.axis_yz[0], zc = geom_.axis_yz[1];
    for (std::size_t k = 0; k < n; ++k) {
      if (!(periodic || (x_[k] >= xlo && x_[k] <= xhi))) continue;
      const auto i = static_cast<std::size_t>(order_[k]);
      const double s = c_.radial ? std::hypot(p.y[i] - yc, p.z[i] - zc) : p.y[i];
      part_.add(pbins_.bin(s), p.vx[i]);
    }
  }
  const auto t1 = std::chrono::steady_clock::now();
  wall_particles_s_ += std::chrono::duration<double>(t1 - t0).count();
  if (fluid_present()) {
    fluid_sample(t, in_window);
    wall_fluid_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  }

  const double norm = normaliser();
  agg_rows_.push_back(row(t, double(ntot), norm > 0 ? double(ntot) / norm : kNaN,
                          double(last_.aggregates), double(last_.free_aggregates),
                          double(last_.wall_aggregates), double(last_.wall_particles),
                          double(last_.largest_free), last_.mean_free, double(last_.singlets)));
  timed_particles_ += double(n);
  ++timed_samples_;
}

void AnalysisModule::fluid_sample(double t, bool in_window) {
#if LBDEM_WITH_FLUID
  const fluid::GridView g = port_->grid();
  if (!(port_->frozen() && fluid_cached_)) {
    // Bin this step's fluid field (the same arithmetic whether it is then reused or not, so a
    // frozen field's cached bins are bit for bit what a fresh read would give).
    port_->fields(rho_, u_);
    const double cu = g.dx / g.dt;
    const fluid::ExchangeFields* ex = port_->exchange();
    step_flu_.clear();
    const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
    double usum = 0;
    long long nodes = 0;
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j) {
        const double y = g.lo[1] + (j + 0.5) * g.dx;
        const double z = g.dim == 3 ? g.lo[2] + (k + 0.5) * g.dx : 0.0;
        const double s = c_.radial ? std::hypot(y - geom_.axis_yz[0], z - geom_.axis_yz[1]) : y;
        const int b = pbins_.bin(s);
        for (int i = 0; i < nx; ++i) {
          const std::size_t node =
              static_cast<std::size_t>(i) +
              static_cast<std::size_t>(nx) *
                  (static_cast<std::size_t>(j) + static_cast<std::size_t>(ny) * std::size_t(k));
          if (g.fluid && !g.fluid[node]) continue;
          const double ux = u_[3 * node] * cu;
          const double eps = ex ? ex->eps[node] : 1.0;
          const double v[kFluidValues] = {ux, eps * ux, eps};
          step_flu_.add(b, v);
          usum += ux;
          ++nodes;
        }
      }
    step_umean_ = nodes ? usum / double(nodes) : kNaN;
    fluid_nodes_ = double(nodes);
    step_dp_ = port_->measured_pressure_drop(rho_);
    fluid_cached_ = port_->frozen();
  }
  if (std::isnan(U_) && step_umean_ > 0) U_ = step_umean_;  // no inlet: the mean u_x
  if (in_window) flu_.merge(step_flu_);
  const double dp = step_dp_;
  if (std::isnan(dp0_)) dp0_ = dp;
  if (in_window) dp_sum_ += dp, ++dp_samples_;
  const double wmean = dp_samples_ ? dp_sum_ / double(dp_samples_) / dp0_ : kNaN;
  dp_rows_.push_back(row(t, dp, dp / dp0_, dp_analytic_ != 0 ? dp / dp_analytic_ : kNaN, wmean));
#else
  (void)t, (void)in_window;
#endif
}

void AnalysisModule::fluid_profile_rows(double t) {
#if LBDEM_WITH_FLUID
  // The instantaneous u_x across the width at x = fluid_profile_at·W (Fig. 15): the node column
  // whose cell holds x; 3D: the central z layer (the mean of the two central ones when nz is
  // even). One block of rows per frame.
  if (!port_ || t == last_fp_time_) return;
  last_fp_time_ = t;
  const fluid::GridView g = port_->grid();
  port_->fields(rho_, u_);
  fluid_cached_ = false;  // rho_/u_ reread; step_flu_ stays valid (same field when frozen)
  const double cu = g.dx / g.dt;
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  const int i = std::clamp(static_cast<int>(std::floor(c_.fluid_at_w * W_ / g.dx)), 0, nx - 1);
  const int k0 = g.dim == 3 ? (nz - 1) / 2 : 0, k1 = g.dim == 3 ? nz / 2 : 0;
  for (int j = 0; j < ny; ++j) {
    double s = 0;
    int cnt = 0;
    for (int k = k0; k <= k1; ++k) {
      const std::size_t node =
          static_cast<std::size_t>(i) +
          static_cast<std::size_t>(nx) *
              (static_cast<std::size_t>(j) + static_cast<std::size_t>(ny) * std::size_t(k));
      if (g.fluid && !g.fluid[node]) continue;
      s += u_[3 * node] * cu;
      ++cnt;
    }
    if (!cnt) continue;
    const double ux = s / cnt;
    fp_rows_.push_back(row(t, (j + 0.5) * g.dx / W_, ux, ux / U_));
  }
#else
  (void)t;
#endif
}

// ------------------------------------------------------------------ tables

std::string AnalysisModule::crossings_text() const {
  std::string s =
      "plane,x_over_W,size,size_open,count,percent_aggregates,particles,percent_particles,"
      "backward,ambiguous\n";
  const CrossingCounts& c = counter_.counts();
  const auto S = static_cast<std::size_t>(c_.classes);
  for (std::size_t k = 0; k < planes_.size(); ++k) {
    double sum_c = 0, sum_p = 0;
    for (std::size_t q = 0; q < S; ++q)
      sum_c += double(c.count[k * S + q]), sum_p += double(c.particles[k * S + q]);
    for (std::size_t q = 0; q < S; ++q) {
      const std::size_t a = k * S + q;
      s += row(double(k), c_.planes_w[k], double(q + 1), q + 1 == S ? 1.0 : 0.0, double(c.count[a]),
               sum_c != 0 ? 100 * double(c.count[a]) / sum_c : kNaN, double(c.particles[a]),
               sum_p != 0 ? 100 * double(c.particles[a]) / sum_p : kNaN, double(c.backward[a]),
               double(c.ambiguous[a]));
    }
  }
  return s;
}

void AnalysisModule::event_rows(double t) {
  // The section's centre and half-width: 2D and ducts the mid-height (and mid-depth), the pipe
  // its axis. ξ is the distance from the centre over the half-width: |2(y − y_c)/H| (a duct:
  // the larger of its two axes' ratios), r/R in a pipe.
  const bool pipe = geom_.shape == scene::Shape::kPipe, three = geom_.dimension == 3;
  const double yc = pipe ? geom_.axis_yz[0] : 0.5 * (geom_.lo[1] + geom_.hi[1]);
  const double zc = pipe ? geom_.axis_yz[1] : 0.5 * (geom_.lo[2] + geom_.hi[2]);
  const double hy = pipe ? geom_.radius : 0.5 * geom_.extent(1);
  const double hz = pipe ? geom_.radius : 0.5 * geom_.extent(2);
  for (const CrossingEvent& e : counter_.events()) {
    const auto c = static_cast<std::size_t>(e.comp);
    const std::int32_t* mem = agg_.member.data() + agg_.first[c];
    double M = 0, sy = 0, sz = 0;
    for (std::int32_t q = 0; q < e.size; ++q) {
      const auto v = static_cast<std::size_t>(mem[q]);
      M += m_[v], sy += m_[v] * y_[v], sz += m_[v] * z_[v];
    }
    const double dy = sy / M - yc, dz = sz / M - zc;
    const double xi = pipe    ? std::sqrt(dy * dy + dz * dz) / hy
                      : three ? std::max(std::fabs(dy) / hy, std::fabs(dz) / hz)
                              : std::fabs(dy) / hy;
    ev_rows_.push_back(row(t, double(e.plane), c_.planes_w[static_cast<std::size_t>(e.plane)],
                           double(e.size), double(e.dir), (sy / M - geom_.lo[1]) / W_,
                           three ? (sz / M - geom_.lo[2]) / W_ : 0.0, xi));
  }
}

std::string AnalysisModule::profiles_text() const {
  std::string s = c_.radial ? "bin,r_over_R" : "bin,y_over_W";
  s += ",particle_vx,particle_vx_over_U,particle_samples";
  const bool fl = fluid_present();
  if (fl)
    s += two_way_ ? ",fluid_ux,fluid_ux_over_U,fluid_eps_ux_over_U,fluid_samples"
                  : ",fluid_ux,fluid_ux_over_U,fluid_samples";
  s += ",U\n";
  const double scale = c_.radial ? geom_.radius : W_;
  for (int b = 0; b < c_.bins; ++b) {
    const double pc = (pbins_.centre(b) - (c_.radial ? 0.0 : geom_.lo[1])) / scale;
    const double vp = part_.mean(b);
    std::string r =
        row(double(b), pc, vp, vp / U_, double(part_.count[static_cast<std::size_t>(b)]));
    r.pop_back();
    if (fl) {
      const double uf = flu_.mean(b, 0);
      r += ',';
      r += two_way_ ? row(uf, uf / U_, flu_.ratio(b, 1, 2) / U_,
                          double(flu_.count[static_cast<std::size_t>(b)]))
                    : row(uf, uf / U_, double(flu_.count[static_cast<std::size_t>(b)]));
      r.pop_back();
    }
    r += ',';
    put(r, U_);
    s += r + '\n';
  }
  return s;
}

void AnalysisModule::write_tables(const std::filesystem::path& dir) const {
  auto join = [](const char* header, const std::vector<std::string>& rows) {
    std::size_t len = 0;
    for (const auto& r : rows) len += r.size();
    std::string s = header;
    s.reserve(s.size() + len);
    for (const auto& r : rows) s += r;
    return s;
  };
  io::write_atomically(dir / "aggregates.csv",
                       join("time,n_tot,n_tot_norm,aggregates,free_aggregates,wall_aggregates,"
                            "wall_particles,largest_free,mean_free_size,singlets\n",
                            agg_rows_));
  io::write_atomically(dir / "crossings.csv", crossings_text());
  if (c_.events)
    io::write_atomically(
        dir / "crossing_events.csv",
        join("time,plane,x_over_W,size,direction,y_over_W,z_over_W,xi\n", ev_rows_));
  io::write_atomically(dir / "profiles.csv", profiles_text());
  if (fluid_present()) {
    io::write_atomically(
        dir / "pressure.csv",
        join("time,dp,dp_over_dp0,dp_over_analytic,window_mean_dp_over_dp0\n", dp_rows_));
    io::write_atomically(dir / "fluid_profile.csv", join("time,y_over_W,ux,ux_over_U\n", fp_rows_));
  }
}

// ------------------------------------------------------------------ report, results

void AnalysisModule::report(Report& r) const {
  r.add("analysis width W", W_, "m", geom_.shape == scene::Shape::kPipe ? "2R" : "height");
  r.add("analysis length L/W", L_ / W_, "-");
  r.add("analysis planes", double(planes_.size()), "-");
  const double loop_dt = pm_ || fluid_module_ ? this->loop_dt() : 0.0;
  const bool every_step = c_.every <= loop_dt;
  r.add("analysis interval", every_step ? loop_dt : c_.every, "s",
        every_step ? "every loop step" : "analysis.every");
  if (c_.every > 0 && every_step)
    r.warn("analysis.every",
           fmt::format("{:g} s is not longer than the loop step {:g} s: the analysis runs every "
                       "loop step",
                       c_.every, loop_dt));
  if (c_.ideal > 0) r.add("ideal N_tot φV/V_p", c_.ideal, "-", "particles.inject");
  if (c_.reference > 0) r.add("reference N_tot", c_.reference, "-", "analysis.reference_count");
  if (!std::isnan(c_.inlet_u) && c_.every > 0) {
    const double d = pm_ ? 2 * pm_->config().max_radius : 0;
    const double move = c_.inlet_u * c_.every;
    if (d > 0 && move > 0.25 * d)
      r.warn("analysis.every",
             fmt::format("aggregates move about U·every = {:.3g} m between analysis steps, more "
                         "than a quarter of a particle diameter ({:.3g} m): crossings near a "
                         "merge or split are missed or misread; lower analysis.every",
                         move, d));
  }
}

void AnalysisModule::results(scene::NamedValues& out) const {
  out.emplace_back("analysis_n_tot", double(n_tot_));
  out.emplace_back("analysis_n_tot_mean", ntot_samples_ ? ntot_sum_ / double(ntot_samples_) : kNaN);
  const double norm = normaliser();
  out.emplace_back("analysis_n_tot_norm", norm > 0 ? double(n_tot_) / norm : kNaN);
  if (c_.ideal > 0) out.emplace_back("analysis_n_tot_ideal", c_.ideal);
  const CrossingCounts& c = counter_.counts();
  const auto S = static_cast<std::size_t>(c_.classes);
  std::int64_t amb = 0, back = 0;
  for (std::size_t a = 0; a < c.count.size(); ++a) amb += c.ambiguous[a], back += c.backward[a];
  out.emplace_back("analysis_ambiguous", double(amb));
  out.emplace_back("analysis_backward", double(back));
  out.emplace_back("analysis_skipped_new", double(c.skipped_new));
  if (!planes_.empty()) {
    const std::size_t k = planes_.size() - 1;
    double sum = 0;
    for (std::size_t q = 0; q < S; ++q) sum += double(c.count[k * S + q]);
    out.emplace_back("analysis_crossings_last_plane", sum);
    for (std::size_t q = 0; q < S; ++q)
      out.emplace_back(
          fmt::format("analysis_last_plane_percent_{}{}", q + 1, q + 1 == S ? "+" : ""),
          sum != 0 ? 100 * double(c.count[k * S + q]) / sum : kNaN);
  }
  if (fluid_present()) {
    out.emplace_back("analysis_dp_window_mean_over_dp0",
                     dp_samples_ ? dp_sum_ / double(dp_samples_) / dp0_ : kNaN);
    out.emplace_back("analysis_U", U_);
  }
  // cost (wall time, not deterministic): the particle part per particle per analysis step, the
  // fluid part (fields, bins, Δp) per fluid node per analysis step
  out.emplace_back("analysis_ns_per_particle",
                   timed_particles_ > 0 ? 1e9 * wall_particles_s_ / timed_particles_ : 0.0);
  if (fluid_present() && timed_samples_ > 0)
    out.emplace_back("analysis_fluid_ns_per_node",
                     1e9 * wall_fluid_s_ / (fluid_nodes_ * double(timed_samples_)));
}

// ------------------------------------------------------------------ checkpoint

void AnalysisModule::save(io::State& s) const {
  const std::string p = "analysis/";
  s.put_scalar(p + "step", std::int64_t{step_});
  s.put(p + "doubles", std::vector<double>{next_, U_, dp0_, n_start_, dp_analytic_, ntot_sum_,
                                           dp_sum_, last_fp_time_, last_.mean_free});
  s.put(p + "integers",
        std::vector<std::int64_t>{ntot_samples_, dp_samples_, n_tot_, last_.aggregates,
                                  last_.free_aggregates, last_.wall_aggregates,
                                  last_.wall_particles, last_.largest_free, last_.singlets});
  s.put(p + "aggregates_rows", agg_rows_);
  if (c_.events) s.put(p + "crossing_events_rows", ev_rows_);
  s.put(p + "pressure_rows", dp_rows_);
  s.put(p + "fluid_profile_rows",
        std::vector<std::string>(fp_rows_.begin(),
                                 fp_rows_.begin() + static_cast<std::ptrdiff_t>(fp_scheduled_)));
  s.put(p + "particle_sum", part_.sum);
  s.put(p + "particle_count", part_.count);
  s.put(p + "fluid_sum", flu_.sum);
  s.put(p + "fluid_count", flu_.count);
  const CrossingCounts& c = counter_.counts();
  s.put(p + "cross_count", c.count);
  s.put(p + "cross_particles", c.particles);
  s.put(p + "cross_backward", c.backward);
  s.put(p + "cross_ambiguous", c.ambiguous);
  s.put_scalar(p + "cross_skipped_new", std::int64_t{c.skipped_new});
  const CrossingPrevious& q = counter_.previous();
  s.put_scalar(p + "prev_valid", std::int64_t{q.valid ? 1 : 0});
  s.put(p + "prev_id", q.id);
  s.put(p + "prev_x", q.x);
  s.put(p + "prev_comp", q.comp);
  s.put(p + "prev_com", q.com);
  s.put(p + "prev_size", q.size);
}

void AnalysisModule::load(const io::State& s) {
  const std::string p = "analysis/";
  step_ = s.integer(p + "step");
  const auto& d = s.get<double>(p + "doubles", 9);
  next_ = d[0], U_ = d[1], dp0_ = d[2], n_start_ = d[3], dp_analytic_ = d[4], ntot_sum_ = d[5];
  dp_sum_ = d[6], last_fp_time_ = d[7], last_.mean_free = d[8];
  const auto& n = s.get<std::int64_t>(p + "integers", 9);
  ntot_samples_ = n[0], dp_samples_ = n[1], n_tot_ = n[2], last_.aggregates = n[3];
  last_.free_aggregates = n[4], last_.wall_aggregates = n[5], last_.wall_particles = n[6];
  last_.largest_free = n[7], last_.singlets = n[8];
  s.get_into(p + "aggregates_rows", agg_rows_);
  // (a checkpoint of a run without crossing events: they are recorded from the restart on)
  ev_rows_.clear();
  if (c_.events && s.has(p + "crossing_events_rows"))
    s.get_into(p + "crossing_events_rows", ev_rows_);
  s.get_into(p + "pressure_rows", dp_rows_);
  s.get_into(p + "fluid_profile_rows", fp_rows_);
  fp_scheduled_ = fp_rows_.size();
  const std::size_t nb = static_cast<std::size_t>(c_.bins);
  part_.sum = s.get<double>(p + "particle_sum", nb);
  part_.count = s.get<std::int64_t>(p + "particle_count", nb);
  flu_.sum = s.get<double>(p + "fluid_sum", nb * kFluidValues);
  flu_.count = s.get<std::int64_t>(p + "fluid_count", nb);
  CrossingCounts& c = counter_.counts();
  const std::size_t nk = planes_.size() * static_cast<std::size_t>(c_.classes);
  c.count = s.get<std::int64_t>(p + "cross_count", nk);
  c.particles = s.get<std::int64_t>(p + "cross_particles", nk);
  c.backward = s.get<std::int64_t>(p + "cross_backward", nk);
  c.ambiguous = s.get<std::int64_t>(p + "cross_ambiguous", nk);
  c.skipped_new = s.integer(p + "cross_skipped_new");
  CrossingPrevious& q = counter_.previous();
  q.valid = s.integer(p + "prev_valid") != 0;
  s.get_into(p + "prev_id", q.id);
  q.x = s.get<double>(p + "prev_x", q.id.size());
  q.comp = s.get<std::int32_t>(p + "prev_comp", q.id.size());
  s.get_into(p + "prev_com", q.com);
  q.size = s.get<std::int32_t>(p + "prev_size", q.com.size());
  // caches of the run before the restart are not valid here
  slot_ids_.clear();
  fluid_cached_ = false;
}

}  // namespace

std::unique_ptr<scene::Module> make_module(const scene::Deck& deck, const scene::Geometry& geom) {
  return std::make_unique<AnalysisModule>(deck, geom);
}

}  // namespace lbdem::analysis
