// The analysis module in the production loop on a small adhesive 2D channel (one-way, the LBM
// field stepped): a checkpoint round trip (save → load into a fresh module → continue) writes
// every CSV bit for bit as the uninterrupted module does (crossing_events.csv included, whose
// events add up to crossings.csv's net counts plane by plane); bad [analysis] input is refused
// naming the key (thread independence: tests/validation/analysis).
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>

#include "lbdem/analysis/analysis_module.hpp"
#include "lbdem/core/error.hpp"
#include "lbdem/io/state.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/simulation.hpp"

namespace {

namespace fs = std::filesystem;
using namespace lbdem;

/// 2D channel H = 100 µm (20 nodes), L = 2H, periodic x, body-force Poiseuille with U = 2 cm/s
/// (shear 6U/H ≈ 1200 s⁻¹: particles collide within a few ms), 40 adhesive particles (γ large
/// enough that most collisions stick), the fluid stepped every loop step (one-way, lbm).
std::string deck_text(const std::string& analysis) {
  return R"(
[simulation]
dimension = 2
steps = 1
[geometry]
shape = "channel"
length = 200e-6
height = 100e-6
periodic = ["x"]
cells_across = 20
[fluid]
tau = 0.8
body_force = [24000.0, 0.0]
initial = "developed"
[particles]
diameter = 10e-6
density = 2600.0
surface_energy = 2e-4
[particles.init]
mode = "random"
count = 40
[coupling]
mode = "one_way"
fluid_field = "lbm"
initial_velocity = "fluid"
[analysis]
planes = [0.5, 1.0, 1.5]
fluid_profile_at = 1.0
)" + analysis;
}

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("lbdem_analysis_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const char* kTables[] = {"aggregates.csv", "crossings.csv",     "profiles.csv",
                         "pressure.csv",   "fluid_profile.csv", "crossing_events.csv"};

/// The rows of a CSV table below its header, split at commas.
std::vector<std::vector<double>> rows_of(const std::string& text) {
  std::vector<std::vector<double>> out;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::istringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) r.push_back(std::strtod(cell.c_str(), nullptr));
    out.push_back(r);
  }
  return out;
}

struct Case {
  scene::Deck deck;
  scene::Scene s;
  explicit Case(const std::string& extra, const std::vector<std::string>& set = {})
      : deck(scene::Deck::from_string(deck_text(extra), scene::full_schema(), set, "<test>")),
        s(scene::build_scene(deck)) {}
};

double result(const scene::Module& m, const std::string& key) {
  scene::NamedValues res;
  m.results(res);
  for (const auto& [k, v] : res)
    if (k == key) return v;
  return -1;
}

TEST(AnalysisModule, CheckpointRoundTripWritesIdenticalTables) {
  omp_set_num_threads(1);
  // Statistics from t = 0.5 ms; analysis every 2 loop steps (5 µs). The restart is placed just
  // before the first analysis step that counts a crossing at the last plane, so that step
  // needs the previous centres of mass from the checkpoint: the module's state is saved before
  // every loop step, and when a step adds a crossing a fresh module loads the state of the
  // step before and takes that step itself. Then both go on for 300 steps, with frames.
  Case r(
      "start = 0.5e-3\nprofile_window = [0.5e-3, 1.5e-3]\nevery = 5e-6\ncrossing_events = true\n");
  const fs::path da = fresh_dir("a"), db = fresh_dir("b");
  r.s.analysis->set_output_dir(da);
  r.s.initialize();
  scene::Module& a = *r.s.analysis;
  std::unique_ptr<scene::Module> b;
  const long frame_every = 150, max_steps = 2000;
  long frame = 0, restart_step = -1, k = 0;
  double crossings = result(a, "analysis_crossings_last_plane");
  for (k = 1; k <= max_steps && (restart_step < 0 || k <= restart_step + 300); ++k) {
    io::State before;
    if (!b) a.save(before);
    r.s.step();
    if (b) {
      b->step();
    } else if (result(a, "analysis_crossings_last_plane") != crossings) {
      b = analysis::make_module(r.deck, r.s.geometry);
      b->connect(r.s.all());
      b->set_output_dir(db);
      b->initialize();  // samples the current state at "t = 0": load() must replace all of it
      b->load(before);
      b->step();
      restart_step = k;
    }
    if (k % frame_every == 0) {  // scheduled frames, as the time loop says
      a.write_frame(da, frame);
      a.output_scheduled();
      if (b) b->write_frame(db, frame), b->output_scheduled();
      ++frame;
    }
  }
  ASSERT_TRUE(b) << "no crossing at the last plane in " << max_steps << " steps";
  a.finish();
  b->finish();
  for (const char* t : kTables) {
    const std::string ta = read(da / t), tb = read(db / t);
    EXPECT_FALSE(ta.empty()) << t;
    EXPECT_EQ(ta, tb) << t << " differs after the restart at step " << restart_step;
  }
  // not a vacuous comparison: the crossing at the restart step was counted by both
  EXPECT_EQ(result(a, "analysis_crossings_last_plane"),
            result(*b, "analysis_crossings_last_plane"));
  EXPECT_EQ(result(a, "analysis_n_tot"), 40.0);
  // The events add up to the net counts: per plane Σ direction = Σ_s count and Σ size·direction
  // = Σ_s particles; every centre inside the section (ξ ≤ 1, y/W in [0, 1]).
  std::map<int, double> net, carried, want_net, want_carried;
  long events = 0;
  for (const auto& e : rows_of(read(da / "crossing_events.csv"))) {
    ASSERT_EQ(e.size(), 8u);
    net[int(e[1])] += e[4], carried[int(e[1])] += e[3] * e[4], ++events;
    EXPECT_GE(e[0], 0.5e-3 * (1 - 1e-12)) << "an event before analysis.start";
    EXPECT_TRUE(e[7] >= 0 && e[7] <= 1 && e[5] >= 0 && e[5] <= 1)
        << "xi " << e[7] << " y/W " << e[5];
  }
  for (const auto& c : rows_of(read(da / "crossings.csv")))
    want_net[int(c[0])] += c[4], want_carried[int(c[0])] += c[6];
  EXPECT_GT(events, 0);
  for (const auto& [k, v] : want_net) {
    EXPECT_EQ(net[k], v) << "plane " << k;
    EXPECT_EQ(carried[k], want_carried[k]) << "plane " << k;
  }
  const std::string agg = read(da / "aggregates.csv");
  EXPECT_EQ(std::count(agg.begin(), agg.end(), '\n'), 1 + 1 + (k - 1) / 2);
  scene::NamedValues ser;
  a.series(ser);
  EXPECT_EQ(ser.size(), 4u);
  fs::remove_all(da);
  fs::remove_all(db);
}

TEST(AnalysisModule, BadInputNamesTheKey) {
  auto fails_on = [](const std::string& set, const std::string& key) {
    try {
      Case r("", {set});
      ADD_FAILURE() << "accepted: " << set;
    } catch (const DeckError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  fails_on("analysis.planes=[0.5, 2.5]", "analysis.planes");              // L/W = 2
  fails_on("analysis.profile_mode=\"radial\"", "analysis.profile_mode");  // a channel
  fails_on("analysis.profile_window=[2e-3, 1e-3]", "analysis.profile_window");
  fails_on("analysis.fluid_profile_at=3.0", "analysis.fluid_profile_at");
  fails_on("analysis.size_classes=1", "analysis.size_classes");
}

}  // namespace
