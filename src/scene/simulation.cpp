// The time loop (design.md "Architecture"): the modules a deck names, sub-cycled DEM inside a
// fluid step, output at intervals, the watchdog, run.json and the progress line.
#include "lbdem/scene/simulation.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <toml++/toml.h>
#include <unistd.h>
#include <vtkVersion.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>

#include "lbdem/core/build_id.hpp"
#include "lbdem/core/error.hpp"
#include "lbdem/core/stop.hpp"
#include "lbdem/io/atomic_file.hpp"
#include "lbdem/io/checkpoint.hpp"
#include "lbdem/io/series.hpp"
#include "lbdem/io/state.hpp"
#include "lbdem/scene/geometry.hpp"
#include "lbdem/scene/module.hpp"
#include "lbdem/scene/progress.hpp"
#include "lbdem/scene/registry.hpp"
#include "restart.hpp"
#include "run_folder.hpp"

namespace lbdem::scene {

namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

Scene build_scene(const Deck& deck) {
  Scene s;
  s.geometry = geometry_from_deck(deck);
  for (const ModuleEntry& e : module_registry()) {
    if (!deck.has(e.table)) continue;
    if (!e.compiled)
      deck.fail(e.table, fmt::format("this lbdem was built without the {} module: rebuild with {}",
                                     e.table, e.build_option));
    std::unique_ptr<Module> m = e.make(deck, s.geometry);
    std::unique_ptr<Module>& slot = m->role() == Role::kFluid       ? s.fluid
                                    : m->role() == Role::kParticles ? s.particles
                                    : m->role() == Role::kAnalysis  ? s.analysis
                                                                    : s.coupling;
    slot = std::move(m);
  }
  if (!s.fluid && !s.particles)
    throw DeckError("fluid", deck.source().string(),
                    "nothing to simulate: the deck has neither a [fluid] nor a [particles] table");
  if (s.fluid && s.particles && !s.coupling)
    deck.fail("particles",
              "a deck with a fluid and particles needs a [coupling] table that says how they "
              "interact: add\n  [coupling]\n  mode = \"one_way\"   # or \"two_way\"\n(see "
              "docs/deck.md, [coupling])");
  if (s.coupling && !(s.fluid && s.particles))
    deck.fail("coupling",
              "[coupling] joins a fluid and particles: the deck needs both a [fluid] "
              "and a [particles] table");
  const std::vector<Module*> all = s.all();
  for (Module* m : all) m->connect(all);

  // Loop step: the fluid step; particles sub-cycle inside it at no more than their own step.
  if (s.fluid) {
    // Over a frozen fluid the coupling may ask for several fluid steps per loop step (its drag
    // refresh interval, coupling.interval); the fluid itself does not step then.
    s.dt = s.fluid->dt() * static_cast<double>(s.coupling ? s.coupling->loop_interval() : 1);
    if (s.particles) {
      const double sub = std::ceil(s.dt / s.particles->dt() - 1e-9);
      // A step that small is a deck error (an impact speed or a stiffness far beyond what the
      // deck means), not a run: refuse it before it runs for days.
      constexpr double kMaxSub = 1e6;
      if (!(sub <= kMaxSub))
        deck.fail("particles",
                  fmt::format("the particles' step {:.3g} s is {:.3g} sub-steps per loop step of "
                              "{:.3g} s (limit {:g}): `lbdem check` shows which criterion sets it "
                              "(an impact speed from particles.init.velocity_rms or "
                              "particles.time_step.impact_speed, the stiffness, the drag)",
                              s.particles->dt(), sub, s.dt, kMaxSub));
      s.n_sub = std::max<long>(1, static_cast<long>(sub));
      s.particles->set_dt(s.dt / static_cast<double>(s.n_sub));
    }
  } else {
    s.dt = s.particles->dt();
  }
  for (Module* m : all) m->set_loop_dt(s.dt);
  // Two ways to say one thing: both in the deck is a conflict; a --set of one replaces the other.
  const auto [has_end, has_steps] = deck.either("simulation.end_time", "simulation.steps");
  const auto [has_every, has_frames] = deck.either("output.every", "output.frames");
  if (!has_end && !has_steps)
    deck.fail("simulation.end_time", "missing: give simulation.end_time (s) or simulation.steps");
  s.steps = has_steps ? deck.integer("simulation.steps")
                      : std::max<long>(1, static_cast<long>(std::ceil(
                                              deck.real("simulation.end_time") / s.dt - 1e-9)));
  const double end = static_cast<double>(s.steps) * s.dt;

  if (has_frames)
    s.frame_every = deck.integer("output.frames") > 0
                        ? end / static_cast<double>(deck.integer("output.frames"))
                        : 0;
  else
    s.frame_every = has_every ? deck.real("output.every") : end / 10;
  if (!deck.boolean("output.vtk")) s.frame_every = 0;
  s.series_every =
      deck.has_value("output.series_every") ? deck.real("output.series_every") : end / 100;

  // Checkpoints: every checkpoint_every loop steps (output.checkpoint_every is rounded to
  // steps in floating point first: an interval beyond the run's end is none before the end).
  const auto [has_ck_every, has_ck_steps] =
      deck.either("output.checkpoint_every", "output.checkpoint_steps");
  if (has_ck_steps) {
    s.checkpoint_every = deck.integer("output.checkpoint_steps");
  } else if (has_ck_every) {
    const double n = std::round(deck.real("output.checkpoint_every") / s.dt);
    s.checkpoint_every = n > double(s.steps) ? 0 : std::max<long>(1, static_cast<long>(n));
  }
  const std::string& ck = deck.string("output.checkpoint_file");
  if (const std::string why = detail::checkpoint_name_problem(ck); !why.empty())
    deck.fail("output.checkpoint_file", fmt::format("{} {}", json_quote(ck), why));
  return s;
}

namespace {

/// `check` and `run` refuse a deck whose memory estimate is above this fraction of what the
/// process may use (the rest: the libraries, the output buffers, the checkpoint's copy).
constexpr double kMemoryFraction = 0.8;

void add_loop_report(const Scene& s, Report& r) {
  const long iv = s.coupling ? s.coupling->loop_interval() : 1;
  r.add("loop step", s.dt, "s",
        !s.fluid ? "particle step"
        : iv > 1 ? fmt::format("{} fluid steps (coupling interval)", iv)
                 : std::string("fluid step"));
  if (s.fluid && s.particles) r.add("particle sub-steps per loop step", double(s.n_sub), "-");
  r.add("steps", double(s.steps), "-");
  r.add("simulated time", double(s.steps) * s.dt, "s");
  double mem = 0, largest = 0;
  const Module* big = nullptr;
  for (Module* m : s.all()) {
    mem += m->memory_bytes();
    if (m->memory_bytes() > largest) largest = m->memory_bytes(), big = m;
  }
  r.add("memory estimate", mem / double(1 << 20), "MiB");
  // A derived number that is not finite (a modulus of 1e-300 Pa gives an infinite collision
  // time) is a deck no module can run: refused here, for every module at once.
  for (const Derived& d : r.derived)
    if (!std::isfinite(d.value)) {
      r.refuse(d.name,
               fmt::format("the deck gives {} = {} {}{}: not a finite number; the keys "
                           "it is derived from are out of any usable range",
                           d.name, d.value, d.unit, d.note.empty() ? "" : " (" + d.note + ")"));
      break;
    }
  std::string limit_name;
  const double limit = detail::memory_limit(&limit_name);
  if (limit > 0) {
    r.add("memory limit", limit / double(1 << 20), "MiB", limit_name);
    if (mem > kMemoryFraction * limit) {
      const bool fluid = big && big->role() == Role::kFluid;
      r.refuse(fluid ? "geometry.cells_across" : "particles",
               fmt::format("the run needs about {:.6g} MiB, more than {:g} % of the {:.6g} MiB "
                           "this process may use ({}); the largest part is the {} ({:.6g} MiB): "
                           "{}",
                           mem / double(1 << 20), 100 * kMemoryFraction, limit / double(1 << 20),
                           limit_name, big ? big->name() : "?", largest / double(1 << 20),
                           fluid ? "lower geometry.cells_across (nodes ∝ cells_across^D) or "
                                   "geometry.length"
                                 : "fewer particles (particles.init.count, particles.inject)"));
    }
  }
}

/// Loop-level warnings that need the deck: keys of one module judged against the run's length.
void add_loop_diagnostics(const Deck& deck, const Scene& s, Report& r) {
  const double end = double(s.steps) * s.dt;
  if (s.analysis && deck.real("analysis.start") >= end)
    r.warn("analysis.start",
           fmt::format("{:g} s is not before the end of the run ({:g} s): no crossing, profile "
                       "or N_tot mean is collected; lower analysis.start or raise "
                       "simulation.end_time",
                       deck.real("analysis.start"), end));
}

std::string derived_json(const Report& r) {
  std::string out = "{";
  for (std::size_t i = 0; i < r.derived.size(); ++i) {
    const auto& d = r.derived[i];
    out += fmt::format("{}{}: {{\"value\": {}, \"unit\": {}, \"note\": {}}}", i ? ", " : "",
                       json_quote(d.name), json_number(d.value), json_quote(d.unit),
                       json_quote(d.note));
  }
  return out + "}";
}

std::string diagnostics_json(const Report& r) {
  std::string out = "[";
  for (std::size_t i = 0; i < r.diagnostics.size(); ++i) {
    const auto& d = r.diagnostics[i];
    const char* level = d.level == Diagnostic::Level::kRefuse    ? "refuse"
                        : d.level == Diagnostic::Level::kWarning ? "warning"
                                                                 : "info";
    out += fmt::format("{}{{\"level\": \"{}\", \"key\": {}, \"message\": {}}}", i ? ", " : "",
                       level, json_quote(d.key), json_quote(d.message));
  }
  return out + "]";
}

std::string values_json(const NamedValues& v) {
  std::string out = "{";
  for (std::size_t i = 0; i < v.size(); ++i)
    out += fmt::format("{}{}: {}", i ? ", " : "", json_quote(v[i].first), json_number(v[i].second));
  return out + "}";
}

struct RunState {
  std::string status = "running";
  std::string message;
  long step = 0;
  long start_step = 0;  ///< the step this run started from (the checkpoint's; 0: a fresh run)
  double wall_s = 0;
  double cell_updates = 0;
  int threads = 1;
  NamedValues results;
};

void write_run_json(const std::filesystem::path& dir, const Deck& deck, const Report& report,
                    const Scene& scene, const RunState& st) {
  const double mlups = st.wall_s > 0 ? st.cell_updates / st.wall_s / 1e6 : 0;
  std::string j = "{\n";
  j += fmt::format("  \"lbdem_version\": {},\n", json_quote(LBDEM_VERSION));
  j += fmt::format("  \"status\": {},\n", json_quote(st.status));
  if (!st.message.empty()) j += fmt::format("  \"message\": {},\n", json_quote(st.message));
  j += fmt::format("  \"deck\": {},\n", json_quote(deck.source().string()));
  j += fmt::format("  \"resolved\": {},\n", deck.to_json());
  j += fmt::format("  \"derived\": {},\n", derived_json(report));
  j += fmt::format("  \"diagnostics\": {},\n", diagnostics_json(report));
  j += fmt::format("  \"results\": {},\n", values_json(st.results));
  j += fmt::format(
      "  \"timings\": {{\"wall_s\": {}, \"steps\": {}, \"planned_steps\": {}, \"start_step\": {}, "
      "\"dt\": {}, \"cell_updates\": {}, \"mlups\": {}, \"threads\": {}}},\n",
      json_number(st.wall_s), st.step, scene.steps, st.start_step, json_number(scene.dt),
      json_number(st.cell_updates), json_number(mlups), st.threads);
  j += fmt::format(
      "  \"versions\": {{\"lbdem\": {}, \"build\": {}, \"compiler\": {}, \"openmp\": {}, \"fmt\": "
      "{}, "
      "\"vtk\": {}, \"tomlplusplus\": \"{}.{}.{}\", \"eigen\": \"{}.{}.{}\"}}\n",
      json_quote(LBDEM_VERSION), json_quote(build_id()), json_quote(__VERSION__), _OPENMP,
      FMT_VERSION, json_quote(vtkVersion::GetVTKVersion()), TOML_LIB_MAJOR, TOML_LIB_MINOR,
      TOML_LIB_PATCH, EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION);
  j += "}\n";
  io::write_atomically(dir / "run.json", j);
  // What run.json says if a second SIGINT/SIGTERM ends the process during the run.
  std::string killed;
  if (st.status == "running") {
    killed = j;
    const std::string from = "\"status\": \"running\"";
    killed.replace(killed.find(from), from.size(),
                   "\"status\": \"failed: killed by a second SIGINT/SIGTERM\"");
  }
  detail::set_kill_record(dir / "run.json", std::move(killed));
}

void print_report(const Report& r, std::FILE* f) {
  for (const auto& d : r.derived)
    fmt::print(f, "  {:<38} {:>14.6g} {:<6}{}\n", d.name, d.value, d.unit,
               d.note.empty() ? "" : "  (" + d.note + ")");
  for (const auto& d : r.diagnostics) {
    const char* tag = d.level == Diagnostic::Level::kRefuse    ? "REFUSED"
                      : d.level == Diagnostic::Level::kWarning ? "warning"
                                                               : "note";
    fmt::print(f, "{}: {}: {}\n", tag, d.key, d.message);
  }
}

}  // namespace

Report check(const Deck& deck) {
  Scene s = build_scene(deck);
  Report r;
  for (Module* m : s.all()) m->report(r);
  add_loop_report(s, r);
  add_loop_diagnostics(deck, s, r);
  return r;
}

void Scene::initialize() {
  // The fluid and the particles first, then the coupling that joins them, then the analysis.
  for (Module* m : {fluid.get(), particles.get(), coupling.get(), analysis.get()})
    if (m) m->initialize();
}

void Scene::step() {
  for (Module* m : all()) m->pre_step();
  if (particles) particles->substeps(n_sub);
  if (coupling) coupling->step();
  if (fluid) fluid->step();
  for (Module* m : all()) m->post_step();
  if (analysis) analysis->step();
}

namespace {

/// Loop state a checkpoint carries besides the modules'. "Scheduled" output is what an
/// uninterrupted run writes too; the row and frame forced at the last step (or at a stop
/// signal) are not scheduled, and a restart drops them, so that the continued series.csv and
/// run.pvd are those of the uninterrupted run, byte for byte.
struct LoopState {
  long frame = 0;              ///< next frame number
  long sched_frame = 0;        ///< frame number after the last scheduled frame
  std::size_t sched_pvd = 0;   ///< run.pvd entries after the last scheduled frame
  std::size_t sched_rows = 0;  ///< series.csv rows after the last scheduled row
  double next_frame = 0, next_series = 0;
  double wall_before = 0;  ///< s, wall time of the runs before this restart
};

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// Next output time after t for interval `every` (a restart whose [output] changed it).
double next_after(double t, double every) {
  return every * (std::floor(t / every * (1 + 1e-12)) + 1);
}

}  // namespace

int run(const Deck& deck, const RunOptions& opt) {
  namespace fs = std::filesystem;
  // From here on SIGINT/SIGTERM only set a flag: the long loops of set-up and the time loop
  // read it (a stop before the first step ends the run with exit code 5 and no checkpoint).
  detail::StopSignals signals;
  Scene scene = build_scene(deck);
  Report report;
  for (Module* m : scene.all()) m->report(report);
  add_loop_report(scene, report);
  add_loop_diagnostics(deck, scene, report);
  if (opt.threads > 0 && opt.threads > omp_get_num_procs())
    report.warn("--threads",
                fmt::format("{} threads on {} processors: the threads share cores, the run is "
                            "slower than with --threads {} (the results are the same)",
                            opt.threads, omp_get_num_procs(), omp_get_num_procs()));
  if (opt.progress) {
    print_report(report, stdout);
  } else {  // quiet: only what needs attention
    Report attention;
    attention.diagnostics = report.diagnostics;
    print_report(attention, stderr);
  }
  if (report.refused()) {
    fmt::print(stderr, "lbdem: the run did not start (see REFUSED above)\n");
    return kExitRefused;
  }

  // A restart reads and checks its checkpoint before anything is written.
  const bool restart = !opt.restart.empty();
  io::State ck;
  long step0 = 0;
  if (restart) {
    try {
      ck = io::read_checkpoint(opt.restart);
      detail::check_meta(ck, deck, opt.restart);
      detail::check_loop_step(ck, scene, opt.restart);
      step0 = detail::checkpoint_step(ck);
    } catch (const io::StateError& e) {
      fmt::print(stderr, "lbdem: cannot restart: {}\n", e.what());
      return kExitDeck;
    }
    if (step0 > scene.steps) {
      fmt::print(stderr,
                 "lbdem: cannot restart: checkpoint '{}' is at step {} (t = {:.6g} s), beyond "
                 "this deck's end ({} steps, t = {:.6g} s): raise simulation.end_time or "
                 "simulation.steps\n",
                 opt.restart.string(), step0, double(step0) * scene.dt, scene.steps,
                 double(scene.steps) * scene.dt);
      return kExitDeck;
    }
    if (step0 == scene.steps) {
      fmt::print(
          "lbdem: checkpoint '{}' is already at the end of this run (step {}): nothing "
          "to do; raise simulation.end_time to continue\n",
          opt.restart.string(), step0);
      return kExitOk;
    }
  }

  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  RunState st;
  st.threads = omp_get_max_threads();
  st.start_step = st.step = step0;
  const fs::path dir = opt.out_dir.empty() ? fs::path("out") / deck.source().stem() : opt.out_dir;
  fs::create_directories(dir);
  const detail::FolderLock folder_lock(dir);  // before any file of ours is touched; for the run
  const fs::path ck_path = dir / deck.string("output.checkpoint_file");
  for (const std::string& f : detail::remove_stale_temporaries(dir))
    fmt::print(stderr, "lbdem: removed '{}' in {}: a temporary file of a process that was killed\n",
               f, dir.string());
  const bool earlier_run = detail::holds_lbdem_run(dir);  // before ours replaces its run.json
  io::write_atomically(dir / "deck.resolved.toml", deck.to_toml());
  write_run_json(dir, deck, report, scene, st);

  io::PvdSeries pvd(dir / "run.pvd");
  io::CsvSeries csv(dir / "series.csv");
  LoopState ls;
  const auto t0 = Clock::now();
  auto wall = [&] {
    return ls.wall_before + std::chrono::duration<double>(Clock::now() - t0).count();
  };
  // run.json always ends with the run's status: on any failure below it says which.
  auto final_json = [&](std::string status, std::string message) {
    st.status = std::move(status);
    st.message = std::move(message);
    st.wall_s = wall();
    try {
      write_run_json(dir, deck, report, scene, st);
    } catch (const std::exception& e) {
      fmt::print(stderr, "lbdem: could not write {}: {}\n", (dir / "run.json").string(), e.what());
      // The run.json of the run's start still says "running": replace it with the status
      // alone, which is small enough to fit where the full record did not (a file-size limit,
      // a nearly full disk), so that run.json never contradicts the exit.
      try {
        io::write_atomically(
            dir / "run.json",
            fmt::format("{{\n  \"lbdem_version\": {},\n  \"status\": {},\n  \"message\": {}\n}}\n",
                        json_quote(LBDEM_VERSION), json_quote(st.status),
                        json_quote(st.message + (st.message.empty() ? "" : "; ") +
                                   "the full run.json could not be written: " + e.what())));
        fmt::print(stderr, "lbdem: wrote its status alone to {}\n", (dir / "run.json").string());
      } catch (const std::exception& e2) {
        fmt::print(stderr, "lbdem: could not write its status either: {}\n", e2.what());
      }
    }
  };
  Progress progress(opt.progress, scene.steps);
  try {
    for (Module* m : scene.all()) m->set_output_dir(dir);
    scene.initialize();
    if (restart) {
      try {
        // Same order as initialize(): the fluid and the particles, then the coupling, then the
        // analysis (a module's load may read what an earlier one restored).
        for (Module* m :
             {scene.fluid.get(), scene.particles.get(), scene.coupling.get(), scene.analysis.get()})
          if (m) m->load(ck);
        csv.load(ck, "loop/");
        pvd.load(ck, "loop/");
        const auto& lf = ck.get<std::int64_t>("loop/frame", 1);
        const auto& nx = ck.get<double>("loop/next", 4);  // next frame, next series, intervals
        ls.frame = ls.sched_frame = static_cast<long>(lf[0]);
        ls.next_frame = same_bits(nx[2], scene.frame_every) ? nx[0]
                        : scene.frame_every > 0
                            ? next_after(double(step0) * scene.dt, scene.frame_every)
                            : 0;
        ls.next_series = same_bits(nx[3], scene.series_every) ? nx[1]
                         : scene.series_every > 0
                             ? next_after(double(step0) * scene.dt, scene.series_every)
                             : 0;
        ls.wall_before = ck.scalar("loop/wall_s");
      } catch (const io::StateError& e) {
        fmt::print(stderr, "lbdem: cannot restart from '{}': {}\n", opt.restart.string(), e.what());
        final_json("failed: cannot restart", e.what());
        return kExitDeck;
      }
      ck = io::State{};  // the modules hold their copies now
      // The frames before the checkpoint: in this folder, or beside the checkpoint (a restart
      // into another folder links or copies them), else run.pvd cannot list them.
      const fs::path origin = opt.restart.has_parent_path() ? opt.restart.parent_path() : ".";
      std::vector<std::string> missing;
      std::error_code ec;
      const bool same_folder = fs::equivalent(origin, dir, ec);
      for (const std::string& f : pvd.files()) {
        if (fs::exists(dir / f)) continue;
        if (!same_folder && fs::is_regular_file(origin / f)) {
          fs::create_hard_link(origin / f, dir / f, ec);
          if (ec) fs::copy_file(origin / f, dir / f, ec);
          if (!ec) continue;
        }
        missing.push_back(f);
      }
      if (!missing.empty()) {
        pvd.drop_if([&](const std::string& f) {
          return std::find(missing.begin(), missing.end(), f) != missing.end();
        });
        fmt::print(stderr,
                   "lbdem: warning: {} frame file{} of the run before the checkpoint (e.g. {}) "
                   "{} neither in {} nor beside the checkpoint: run.pvd lists only the frames "
                   "that are there\n",
                   missing.size(), missing.size() == 1 ? "" : "s", missing.front(),
                   missing.size() == 1 ? "is" : "are", dir.string(), origin.string());
      }
      ls.sched_pvd = pvd.size();
      ls.sched_rows = csv.rows();
    }
    stop_point(restart ? "set-up (the restart)" : "set-up");

    // What this run will list; other runs' frames and tables in the folder go (a folder shows
    // one run: a later frame of an earlier, longer run would otherwise stay in ParaView's view).
    {
      std::vector<std::string> keep = pvd.files();
      keep.insert(keep.end(), {"series.csv", "run.pvd"});
      if (scene.analysis)
        keep.insert(keep.end(), {"aggregates.csv", "crossings.csv", "profiles.csv", "pressure.csv",
                                 "fluid_profile.csv"});
      const std::vector<std::string> removed =
          earlier_run ? detail::remove_other_outputs(dir, keep) : std::vector<std::string>{};
      if (!removed.empty())
        fmt::print(restart ? stdout : stderr,
                   "lbdem: note: removed {} file{} of {} from {} (e.g. {})\n", removed.size(),
                   removed.size() == 1 ? "" : "s",
                   restart ? "the part after the checkpoint" : "an earlier run", dir.string(),
                   removed.front());
    }

    auto write_frame = [&](double t, bool scheduled) {
      // Fluid first: ParaView numbers the blocks in the order the parts first appear. The
      // analysis rewrites its tables (no frame files).
      for (Module* m : {scene.fluid.get(), scene.particles.get(), scene.analysis.get()}) {
        if (!m) continue;
        for (const auto& file : m->write_frame(dir, ls.frame))
          pvd.add(t, m == scene.fluid.get() ? 0 : 1, file, m->name());
        if (scheduled) m->output_scheduled();
      }
      pvd.write();
      ++ls.frame;
      if (scheduled) ls.sched_frame = ls.frame, ls.sched_pvd = pvd.size();
    };
    auto add_series = [&](long step, double t, bool scheduled) {
      NamedValues row{{"step", double(step)}, {"time", t}};
      for (Module* m : scene.all()) m->series(row);
      csv.add(row);
      if (scheduled) ls.sched_rows = csv.rows();
    };

    double cell_updates_per_step = 0;
    for (Module* m : scene.all()) cell_updates_per_step += m->cell_updates_per_step();

    // Checkpoints: every scene.checkpoint_every loop steps, at the end, and on SIGINT/SIGTERM.
    const long ck_every = scene.checkpoint_every;
    const bool ck_at_end = deck.boolean("output.checkpoint_at_end");
    auto write_checkpoint = [&](long step) {
      io::State s;
      for (Module* m : scene.all()) m->save(s);
      s.put_scalar("loop/step", std::int64_t{step});
      s.put_scalar("loop/time", double(step) * scene.dt);
      s.put("loop/frame", std::vector<std::int64_t>{ls.sched_frame});
      s.put("loop/next", std::vector<double>{ls.next_frame, ls.next_series, scene.frame_every,
                                             scene.series_every});
      s.put_scalar("loop/wall_s", wall());
      csv.save(s, "loop/", ls.sched_rows);
      pvd.save(s, "loop/", ls.sched_pvd);
      detail::put_meta(s, deck);
      io::write_checkpoint(ck_path, s);
    };

    const long watchdog_every = deck.integer("simulation.watchdog_every");
    if (!restart) {
      ls.next_frame = scene.frame_every, ls.next_series = scene.series_every;
      if (scene.frame_every > 0) write_frame(0, true);
      add_series(0, 0, true);
    }
    csv.write();
    if (restart && (pvd.size() > 0 || scene.frame_every > 0)) pvd.write();  // drop later frames
    int stop_signal = 0;
    try {
      for (long step = step0 + 1; step <= scene.steps; ++step) {
        scene.step();
        st.step = step;
        const double t = double(step) * scene.dt;
        const bool last = step == scene.steps;
        if (step % watchdog_every == 0 || last)
          for (Module* m : scene.all()) m->check_health(step);
        stop_signal = detail::StopSignals::received();
        if (step == opt.stop_after_step) stop_signal = SIGTERM;
        const bool stop = stop_signal != 0 && !last;
        if (scene.series_every > 0 && t >= ls.next_series * (1 - 1e-12)) {
          add_series(step, t, true);
          ls.next_series += scene.series_every;
          if (csv.rows() % 20 == 0) csv.write();
        } else if (scene.series_every > 0 && (last || stop)) {
          add_series(step, t, false);
        }
        const bool frame_due = scene.frame_every > 0 && t >= ls.next_frame * (1 - 1e-12);
        if (frame_due || (scene.frame_every > 0 && (last || stop))) {
          write_frame(t, frame_due);
          csv.write();
          if (frame_due) ls.next_frame += scene.frame_every;
        }
        st.wall_s = wall();
        st.cell_updates = cell_updates_per_step * double(step);
        if (stop || (ck_every > 0 && step % ck_every == 0) || (last && ck_at_end)) {
          csv.write();
          write_checkpoint(step);
        }
        if (stop) break;
        std::string note;
        for (Module* m : scene.all()) {
          const std::string n = m->progress_note();
          if (!n.empty()) note += (note.empty() ? "" : " ") + n;
        }
        progress.update(step, t, st.wall_s, st.cell_updates, note, &scene);
      }
    } catch (const WatchdogError& e) {
      progress.finish();
      fmt::print(stderr, "lbdem: watchdog: {}\n", e.what());
      try {
        write_frame(double(st.step) * scene.dt, false);
        fmt::print(stderr, "lbdem: last snapshot written to {} (frame {})\n", dir.string(),
                   ls.frame - 1);
      } catch (const std::exception& w) {
        fmt::print(stderr, "lbdem: could not write the last snapshot: {}\n", w.what());
      }
      csv.write();
      for (Module* m : scene.all()) m->finish();
      final_json("watchdog", e.what());
      return kExitWatchdog;
    }
    progress.finish();
    csv.write();
    for (Module* m : scene.all()) m->finish();
    st.wall_s = wall();
    if (stop_signal != 0 && st.step < scene.steps) {
      const std::string msg = fmt::format(
          "stopped by {} after step {} of {} (t = {:.6g} s); checkpoint {}; continue with: "
          "lbdem run {} --restart {}",
          signal_name(stop_signal), st.step, scene.steps, double(st.step) * scene.dt,
          ck_path.string(), deck.source().string(), ck_path.string());
      final_json("interrupted", msg);
      fmt::print(stderr, "lbdem: {}\n", msg);
      return kExitInterrupted;
    }
    for (Module* m : scene.all()) m->results(st.results);
    final_json("completed", "");
  } catch (const StopRequested& e) {
    progress.finish();
    const std::string msg =
        restart ? fmt::format(
                      "{}; the checkpoint {} is unchanged: continue with: lbdem run {} "
                      "--restart {}",
                      e.what(), opt.restart.string(), deck.source().string(), opt.restart.string())
                : fmt::format("{}; nothing to continue: run the deck again", e.what());
    final_json("interrupted", msg);
    fmt::print(stderr, "lbdem: {}\n", msg);
    return kExitInterrupted;
  } catch (const std::exception& e) {
    progress.finish();
    std::string why = e.what();
    why = why.substr(0, why.find('\n'));  // the status is one short line; message has it all
    if (why.size() > 160) why = why.substr(0, 157) + "...";
    final_json("failed: " + why, e.what());
    throw;
  }
  if (opt.progress)
    for (const auto& [k, v] : st.results) fmt::print("result {} = {:.6g}\n", k, v);
  fmt::print("lbdem: {}; output in {}\n",
             progress.summary(st.step, double(st.step) * scene.dt, st.wall_s, st.cell_updates),
             dir.string());
  return kExitOk;
}

}  // namespace lbdem::scene
