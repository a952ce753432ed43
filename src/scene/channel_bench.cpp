// `lbdem bench channel`: time to solution of the seed paper's two scenes (issue 8), run through
// a deck and the production loop (build_scene, Scene::initialize/step):
//  - channel2d: the 2D channel, H = 0.25 mm, L = 8H, periodic along x, body force
//    G = 12μU/H² = 560 N/m³ (mean U = 2.9167 mm/s), ≈ 640 particles from a random fill at area
//    fraction 0.1, φ = 15000 (γ = φ ρ_p U² R* = 8.29e-4 J/m²), E* = 6.5 MPa, one-way Stokes drag in
//    the developed flow, frozen (fluid_field = "analytic", the paper's one-way assumption and the
//    inputs/paper decks'; "steady" would spend ≈ 10 s developing the LBM flow first), JKR freeze
//    walls;
//  - pipe3d: the 3D pipe, R = 0.125 mm, L = 16R, periodic, G = 8μU/R² = 1493 N/m³, 25 nodes
//    across, τ = 0.8 and the drag held per fluid step (the paper deck D.1's own settings),
//    interpolated walls, ≈ 9 400 particles at volume fraction 0.05, two-way (Beetstra, Peskin-4,
//    4 filter passes), the same particles (the paper's case D.1).
// Each runs a fixed slice of physical time and reports simulated seconds per wall second, the
// extrapolated wall time of the paper's full case (10 s in 2D, 4.3 s in 3D) and where the time
// goes: fluid, neighbours, contacts, drag and coupling, integration, analysis, output.
#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

#include "lbdem/dem/particle_module.hpp"
#include "lbdem/io/checkpoint.hpp"
#include "lbdem/io/state.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/registry.hpp"
#include "lbdem/scene/simulation.hpp"

namespace lbdem::scene {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr double kU = 2.9167e-3;       // m/s, the paper's mean velocity (Table 1, case A)
constexpr double kMu = 1.0e-3;         // Pa s
constexpr double kGamma = 8.29446e-4;  // J/m², φ = 15000: γ = φ ρ_p U² R*, R* = 2.5 µm

/// The paper's particles (one place for both scenes): E* = 6.5 MPa, φ = 15 000, the paper's
/// one-way contact switches and the freeze wall.
std::string particles_block() {
  return fmt::format(R"([particles]
diameter = 1.0e-5
density = 2600.0
effective_modulus = 6.5e6
poisson_ratio = 0.3
surface_energy = {}
restitution = 0.5
[particles.contact]
tangential = "none"
rolling = "none"
twisting = "none"
[particles.walls]
adhesion = true
freeze = true
)",
                     kGamma);
}

std::string channel2d_deck(long steps) {
  const double H = 2.5e-4;
  return fmt::format(R"(
[simulation]
dimension = 2
steps = {steps}
seed = 1
[geometry]
shape = "channel"
length = {L:.17g}
height = {H:.17g}
periodic = ["x"]
cells_across = 50
[fluid]
density = 1000.0
viscosity = {mu}
tau = 0.8
body_force = [{G:.17g}, 0.0]
initial = "developed"
{particles}[particles.init]
mode = "random"
solid_fraction = 0.1
[coupling]
mode = "one_way"
fluid_field = "analytic"
drag = "stokes"
initial_velocity = "fluid"
[output]
vtk = false
)",
                     fmt::arg("steps", steps), fmt::arg("L", 8 * H), fmt::arg("H", H),
                     fmt::arg("mu", kMu), fmt::arg("G", 12 * kMu * kU / (H * H)),
                     fmt::arg("particles", particles_block()));
}

std::string pipe3d_deck(long steps) {
  const double R = 1.25e-4;
  return fmt::format(R"(
[simulation]
dimension = 3
steps = {steps}
seed = 1
[geometry]
shape = "pipe"
length = {L:.17g}
radius = {R:.17g}
periodic = ["x"]
cells_across = 25
[fluid]
density = 1000.0
viscosity = {mu}
tau = 0.8
body_force = [{G:.17g}, 0.0, 0.0]
walls = "interpolated"
initial = "developed"
{particles}[particles.init]
mode = "random"
solid_fraction = 0.05
[coupling]
mode = "two_way"
drag = "beetstra"
kernel = "peskin4"
filter_passes = 4
drag_update = "fluid_step"
initial_velocity = "fluid"
[output]
vtk = false
)",
                     fmt::arg("steps", steps), fmt::arg("L", 16 * R), fmt::arg("R", R),
                     fmt::arg("mu", kMu), fmt::arg("G", 8 * kMu * kU / (R * R)),
                     fmt::arg("particles", particles_block()));
}

/// Forwards every call to the module it owns and adds the wall time of pre_step() and step() to
/// a counter: the bench times each module of the production loop without changing the loop.
class TimedModule final : public Module {
 public:
  explicit TimedModule(std::unique_ptr<Module> m) : m_(std::move(m)) {}
  Module& inner() { return *m_; }
  double seconds = 0;

  std::string name() const override { return m_->name(); }
  Role role() const override { return m_->role(); }
  void connect(const std::vector<Module*>& s) override { m_->connect(s); }
  void pre_step() override {
    const auto t0 = Clock::now();
    m_->pre_step();
    seconds += since(t0);
  }
  void initialize() override { m_->initialize(); }
  double dt() const override { return m_->dt(); }
  void set_dt(double dt_s) override { m_->set_dt(dt_s); }
  long loop_interval() const override { return m_->loop_interval(); }
  void set_loop_dt(double dt_s) override { m_->set_loop_dt(dt_s); }
  void step() override {
    const auto t0 = Clock::now();
    m_->step();
    seconds += since(t0);
  }
  void substeps(long count) override {
    const auto t0 = Clock::now();
    m_->substeps(count);
    seconds += since(t0);
  }
  void post_step() override {
    const auto t0 = Clock::now();
    m_->post_step();
    seconds += since(t0);
  }
  double cell_updates_per_step() const override { return m_->cell_updates_per_step(); }
  double particle_updates_per_step() const override { return m_->particle_updates_per_step(); }
  std::vector<std::string> write_frame(const std::filesystem::path& dir, long frame) override {
    return m_->write_frame(dir, frame);
  }
  void series(NamedValues& out) const override { m_->series(out); }
  void report(Report& r) const override { m_->report(r); }
  void check_health(long step) const override { m_->check_health(step); }
  void results(NamedValues& out) const override { m_->results(out); }
  double memory_bytes() const override { return m_->memory_bytes(); }
  std::string progress_note() const override { return m_->progress_note(); }
  void save(io::State& s) const override { m_->save(s); }
  void load(const io::State& s) override { m_->load(s); }

 private:
  std::unique_ptr<Module> m_;
};

TimedModule* wrap(std::unique_ptr<Module>& slot) {
  if (!slot) return nullptr;
  auto t = std::make_unique<TimedModule>(std::move(slot));
  TimedModule* raw = t.get();
  slot = std::move(t);
  return raw;
}

struct Case {
  std::string scene;
  std::string (*deck)(long) = nullptr;
  long steps;                        ///< fluid steps in the timed slice (a state: loop steps)
  double full_s;                     ///< simulated time of the paper's full case
  double series_every;               ///< s, the paper decks' series.csv interval (inputs/paper)
  long frames;                       ///< VTK frames over the full case (inputs/paper)
  std::string state = "early";       ///< early (the bench's own start), or a checkpoint's stem
  std::filesystem::path checkpoint;  ///< a late state: restarted from here with its deck
};

/// The DEM team policy of this run (DemSolver: LBDEM_DEM_TEAM=all | one, else adaptive).
std::string team_policy() {
  const char* e = std::getenv("LBDEM_DEM_TEAM");
  const std::string v = e ? e : "";
  return v == "all" || v == "one" ? v : "adaptive";
}

struct Parts {
  double fluid = 0, neighbors = 0, contacts = 0, coupling = 0, integration = 0, analysis = 0,
         output = 0, total = 0;
};

void run_case(const Case& c, int threads, const BenchOptions& o) {
  omp_set_num_threads(threads);
  io::State ck;
  std::vector<std::string> sets = o.sets;
  std::string text;
  if (!c.checkpoint.empty()) {
    ck = io::read_checkpoint(c.checkpoint);
    text = ck.string("meta/deck_resolved");
    sets.push_back("output.vtk=false");
  } else {
    text = c.deck(c.steps);
  }
  const Deck deck = Deck::from_string(text, full_schema(), sets, "bench_channel_" + c.scene);
  const auto ts = Clock::now();
  Scene s = build_scene(deck);
  TimedModule* tp = wrap(s.particles);
  TimedModule* tc = wrap(s.coupling);
  TimedModule* tf = wrap(s.fluid);
  TimedModule* ta = wrap(s.analysis);
  s.initialize();
  if (!c.checkpoint.empty()) {
    // The restart's order (simulation.cpp): fluid and particles, then coupling, then analysis.
    for (TimedModule* m : {tf, tp, tc, ta})
      if (m) m->inner().load(ck);
    s.steps = c.steps;
  } else if (s.fluid) {
    // The slice is c.steps fluid steps of simulated time, whatever the coupling interval.
    s.steps = std::max<long>(1, std::lround(double(c.steps) * s.fluid->dt() / s.dt));
  }
  const double setup = since(ts);
  auto& pm = dynamic_cast<dem::ParticleModule&>(tp->inner());
  const dem::DemPhaseTimes d0 = pm.solver().phase_times();
  const dem::MultirateStats mr0 = pm.solver().multirate_stats();
  const long n0 = static_cast<long>(pm.solver().particles().size());
  const double t_sim0 = pm.solver().time();
  const auto t0 = Clock::now();
  const long interval = s.fluid ? std::lround(s.dt / s.fluid->dt()) : 1;
  for (long k = 0; k < s.steps; ++k) s.step();
  const double wall = since(t0);
  const dem::DemPhaseTimes d1 = pm.solver().phase_times();
  const dem::MultirateStats mr1 = pm.solver().multirate_stats();
  const double slice = pm.solver().time() - t_sim0;
  const long dem_steps = d1.steps - d0.steps;
  // Share of the particle-steps that free flights replaced (multi-rate; of all the slice's
  // particle-steps: the first sub-step of each fluid step and declined windows count as busy).
  const double all_ps = double(dem_steps) * 0.5 * double(n0 + pm.solver().particles().size());
  const double free_share = all_ps > 0 ? (mr1.free - mr0.free) / all_ps : 0.0;
  const double island_share = all_ps > 0 ? (mr1.island - mr0.island) / all_ps : 0.0;

  // Output of the full case at the paper decks' cadence, from one series row and one frame
  // written here (to a scratch folder): cost per simulated second, scaled to the slice.
  const auto dir = std::filesystem::temp_directory_path() /
                   fmt::format("lbdem_bench_channel_{}_{}", c.scene, ::getpid());
  std::filesystem::create_directories(dir);
  auto to = Clock::now();
  NamedValues row;
  for (Module* m : s.all()) m->series(row);
  const double t_series = since(to);
  to = Clock::now();
  for (Module* m : {s.fluid.get(), s.particles.get()})
    if (m) m->write_frame(dir, 0);
  const double t_frame = since(to);
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  const double out_per_sim_s =
      t_series / c.series_every + t_frame * static_cast<double>(c.frames) / c.full_s;

  Parts p;
  p.fluid = tf ? tf->seconds : 0;
  p.analysis = ta ? ta->seconds : 0;
  p.neighbors = d1.neighbors - d0.neighbors;
  p.contacts = d1.contacts - d0.contacts;
  p.integration = d1.integrate - d0.integrate + (d1.multirate - d0.multirate);
  p.coupling = (tc ? tc->seconds : 0) + (d1.hooks - d0.hooks);
  p.output = out_per_sim_s * slice;
  p.total = wall + p.output;
  // What the particle module spends outside its solver's phases (probe, bookkeeping): with the
  // loop's own overhead in "other".
  const double other = p.total - (p.fluid + p.analysis + p.neighbors + p.contacts + p.integration +
                                  p.coupling + p.output);
  const double rate = slice / p.total;  // simulated s per wall s, output included
  const double full = setup + c.full_s / rate;
  const long n = static_cast<long>(pm.solver().particles().size());
  const double us_step = dem_steps > 0 ? 1e6 * wall / double(dem_steps) : 0;
  auto share = [&](double x) { return p.total > 0 ? x / p.total : 0.0; };
  if (o.json)
    fmt::print(
        "{{\"bench\": \"channel\", \"scene\": \"{}\", \"state\": \"{}\", \"n\": {}, \"n_start\": "
        "{}, \"threads\": {}, "
        "\"team\": {}, \"fluid_steps\": {}, \"interval\": {}, \"substeps\": {}, \"dem_steps\": {}, "
        "\"dt_dem\": "
        "{:.6g}, \"slice_sim_s\": {:.6g}, \"wall_s\": {:.6g}, \"setup_wall_s\": {:.6g}, "
        "\"us_per_dem_step\": {:.6g}, \"sim_s_per_wall_s\": {:.6g}, \"full_case_sim_s\": {}, "
        "\"full_case_wall_s\": {:.6g}, \"fluid_share\": {:.4f}, \"neighbors_share\": {:.4f}, "
        "\"contacts_share\": {:.4f}, \"coupling_share\": {:.4f}, \"integration_share\": {:.4f}, "
        "\"analysis_share\": {:.4f}, \"output_share\": {:.4f}, \"other_share\": {:.4f}, "
        "\"frozen\": {}, \"dem_team\": \"{}\", \"multirate_free_fraction\": {:.4f}, "
        "\"multirate_windows\": {}, \"multirate_early\": {}, \"multirate_island_fraction\": "
        "{:.4f}, \"multirate_island_rejects\": {}, \"multirate_island_excess\": {}}}\n",
        c.scene, c.state, n, n0, threads, d1.team, s.steps * interval, interval, s.n_sub, dem_steps,
        pm.solver().dt(), slice, wall, setup, us_step, rate, c.full_s, full, share(p.fluid),
        share(p.neighbors), share(p.contacts), share(p.coupling), share(p.integration),
        share(p.analysis), share(p.output), share(other), pm.solver().stats().frozen, team_policy(),
        free_share, mr1.windows - mr0.windows, mr1.early - mr0.early, island_share,
        mr1.island_rejects - mr0.island_rejects, mr1.island_excess - mr0.island_excess);
  else
    fmt::print(
        "{:>9} {:>10} {:>6} {:>7} {:>8} {:>9.3g} {:>8.2f} {:>10.4g} {:>12.4g} {:>11} "
        "{:>5.0f}% {:>5.0f}% {:>5.0f}% {:>5.0f}% {:>5.0f}% {:>5.0f}% {:>5.0f}% {:>5.0f}% "
        "{:>5.0f}%\n",
        c.scene, c.state, n, threads, dem_steps, slice, wall, us_step, rate,
        fmt::format("{:.1f} min", full / 60), 100 * share(p.fluid), 100 * share(p.neighbors),
        100 * share(p.contacts), 100 * share(p.coupling), 100 * share(p.integration),
        100 * share(p.analysis), 100 * share(p.output), 100 * share(other), 100 * free_share);
  std::fflush(stdout);
}

}  // namespace

std::string channel_bench_deck(const std::string& scene, long steps) {
  if (scene == "channel2d") return channel2d_deck(steps);
  if (scene == "pipe3d") return pipe3d_deck(steps);
  throw std::invalid_argument("channel_bench_deck: no scene \"" + scene +
                              "\" (channel2d or pipe3d)");
}

int run_channel_bench(const BenchOptions& o) {
  // Slices: 2D 2000 fluid steps (5 ms, 62 000 DEM steps), 3D 20 fluid steps (0.1 ms, 1240 DEM
  // steps); --quick: 200 and 3. The paper decks write series.csv every 0.00428567 s and 100
  // frames over the run (inputs/paper/2d_A4.toml, 3d_D1.toml).
  std::vector<Case> cases;
  if (o.states.empty()) {
    cases = {{"channel2d",
              channel2d_deck,
              o.quick ? 200L : 2000L,
              9.94274,
              0.00428567,
              100,
              "early",
              {}},
             {"pipe3d", pipe3d_deck, o.quick ? 3L : 20L, 4.28567, 0.00428567, 100, "early", {}}};
  } else {
    // Late states: each checkpoint with its own deck (a paper deck: its end time is the full
    // case, its series and frame cadence the output's), timed over a slice of loop steps.
    for (const std::string& f : o.states) {
      const io::State ck = io::read_checkpoint(f);
      const Deck d = Deck::from_string(ck.string("meta/deck_resolved"), full_schema(), o.sets, f);
      if (const std::string why = restart_mismatch(d, f); !why.empty())
        throw std::runtime_error("bench channel --state " + f + ": " + why +
                                 " (make the states with this binary: tools/bench_states.sh)");
      Case c;
      c.scene = d.integer("simulation.dimension") == 2 ? "channel2d" : "pipe3d";
      c.steps = o.state_steps > 0 ? o.state_steps : 200;
      // The paper's full case (the early state's): the checkpoint's deck ends at the state.
      c.full_s = d.integer("simulation.dimension") == 2 ? 9.94274 : 4.28567;
      c.series_every =
          d.has_value("output.series_every") ? d.real("output.series_every") : c.full_s / 100;
      c.frames = d.has_value("output.frames") ? d.integer("output.frames") : 10;
      c.state = std::filesystem::path(f).stem().string();
      c.checkpoint = f;
      cases.push_back(c);
    }
  }
  if (!o.json)
    fmt::print(
        "{:>9} {:>10} {:>6} {:>7} {:>8} {:>9} {:>8} {:>10} {:>12} {:>11} {:>6} {:>6} {:>6} "
        "{:>6} {:>6} {:>6} {:>6} {:>6} {:>6}\n",
        "scene", "state", "n", "threads", "dem_st", "slice_s", "wall_s", "us/dem_st",
        "sim_s/wall_s", "full_case", "fluid", "neigh", "cont", "coupl", "integ", "anal", "output",
        "other", "free");
  for (const Case& c : cases)
    for (int th : o.threads) run_case(c, th, o);
  return 0;
}

}  // namespace lbdem::scene
