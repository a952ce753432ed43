// Bitwise restart (issue 7, item 4): run N steps uninterrupted; run N/2 (checkpoint at the end),
// restart from it to N; the final checkpoints must agree entry by entry, bit for bit (wall-clock
// times excepted), and series.csv, run.pvd and every frame must be the same bytes — at 1 and at
// 2 threads, for (a) a dry DEM box with JKR contacts, friction, damping and adhesive walls,
// (b) the one-way 2D channel (frozen steady LBM field), (c) two-way 3D: the pipe (inlet, outlet,
// interpolated walls, freeze wall, Beetstra) and the settling sphere (periodic, hold_suspension,
// self-induced velocity correction). The settings make each case rebuild its neighbour list
// many times (small skin), so the contact history crosses the restart through rebuilds.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <variant>

#include "../validation_line.hpp"
#include "restart_case.hpp"

namespace lbdem::restart_test {
namespace {

/// (a) 1000 JKR spheres, 10 cm/s rms: contacts with particles and walls form within 600 steps.
const Case kDemBox{"dem_box_agglomeration.toml",
                   {"particles.init.velocity_rms=0.1", "particles.neighbor.skin=2e-7",
                    "output.series_every=1e-6", "output.every=5e-6"}};
/// (b) One-way channel: the develop phase capped (the deck starts developed).
const Case kChannel{"channel_oneway_2d.toml",
                    {"coupling.steady_max_steps=200", "particles.neighbor.skin=2e-7",
                     "output.series_every=1e-5", "output.every=4e-5"}};
/// (c) Two-way pipe: particles start with random velocities (some freeze on the wall).
const Case kPipe{"pipe_twoway_3d.toml",
                 {"geometry.length=2.5e-4", "coupling.initial_velocity=deck",
                  "particles.init.velocity_rms=0.05", "particles.init.solid_fraction=0.03",
                  "particles.neighbor.skin=2e-7", "output.series_every=1e-5", "output.every=2e-5"}};
/// (c') Two-way settling in a periodic cube.
const Case kSettling{"settling_3d.toml",
                     {"geometry.cells_across=16", "output.series_every=1e-4", "output.every=3e-4"}};

/// (d) The paper's quick 2D case A.4 (inlet, outlet, injection, freeze wall, analysis): a random
/// fill at the paper's area fraction so that aggregates cross the analysis planes within the
/// test, and an injection rate 200× the deck's so that the crowded slab delays particles.
const Case kPaper2d{
    "paper/quick/2d_A4.toml",
    {"particles.init.mode=\"random\"", "particles.init.solid_fraction=0.1",
     "particles.inject.rate=2e5", "analysis.start=0", "analysis.every=5e-6",
     "particles.neighbor.skin=2e-7", "output.series_every=2.5e-5", "output.every=2.5e-4"}};

/// Uninterrupted N steps vs N/2 + restart to N, at `threads`. Returns the wall time.
double check_restart(const Case& c, long n, int threads, const std::string& tag) {
  TempDir dir(tag + "_t" + std::to_string(threads));
  const RunResult full = run(c, n, threads, dir / "full");
  EXPECT_EQ(full.rc, kExitOk) << c.deck << ": uninterrupted run";
  const RunResult half = run(c, n / 2, threads, dir / "half");
  EXPECT_EQ(half.rc, kExitOk) << c.deck << ": half run";
  EXPECT_EQ(io::read_checkpoint(dir / "half/checkpoint.h5").integer("loop/step"), n / 2);
  copy_folder(dir / "half", dir / "cont");
  const RunResult cont = run(c, n, threads, dir / "cont", dir / "cont/checkpoint.h5");
  EXPECT_EQ(cont.rc, kExitOk) << c.deck << ": restarted run";
  const io::State a = io::read_checkpoint(dir / "full/checkpoint.h5");
  const io::State b = io::read_checkpoint(dir / "cont/checkpoint.h5");
  EXPECT_EQ(b.integer("loop/step"), n);
  EXPECT_GT(a.entries().size(), 20u);
  const std::string sd = state_diff(a, b);
  EXPECT_TRUE(sd.empty()) << c.deck << " at " << threads
                          << " thread(s): final states differ:" << sd;
  const std::string od = output_diff(dir / "full", dir / "cont");
  EXPECT_TRUE(od.empty()) << c.deck << " at " << threads << " thread(s): outputs differ:" << od;
  EXPECT_EQ(read_file(dir / "full/series.csv"), read_file(dir / "cont/series.csv"));
  // The restart really continued: it took only the steps after the checkpoint (run.json's
  // start_step; a run that ignored --restart and began again at step 0 gives the same bits and
  // would pass every comparison above), at the thread count asked for.
  EXPECT_EQ(run_json_timing(dir / "full", "start_step"), 0) << c.deck;
  EXPECT_EQ(run_json_timing(dir / "cont", "start_step"), n / 2) << c.deck << ": restarted run";
  EXPECT_EQ(run_json_timing(dir / "cont", "steps"), n) << c.deck;
  EXPECT_EQ(run_json_timing(dir / "cont", "threads"), threads) << c.deck;
  EXPECT_EQ(run_json_timing(dir / "full", "threads"), threads) << c.deck;
  return full.wall_s + half.wall_s + cont.wall_s;
}

void check_case(const Case& c, long n, const std::string& tag) {
  double wall = 0;
  for (int threads : {1, 2}) wall += check_restart(c, n, threads, tag);
  // error: 1 when any entry, row or frame differs (bitwise comparison), else 0
  test::print_validation("restart_" + tag, ::testing::Test::HasFailure() ? 1.0 : 0.0, wall,
                         fmt::format("steps={} threads=1,2", n));
}

TEST(Restart, DemBoxWithJkrContactsAndWallsIsBitwise) {
  check_case(kDemBox, 600, "dem_box");
}

TEST(Restart, OneWayChannel2dIsBitwise) {
  check_case(kChannel, 40, "channel_oneway_2d");
}

TEST(Restart, PaperChannelWithInjectionAndAnalysisIsBitwise) {
  check_case(kPaper2d, 800, "paper_2d_A4");
}

TEST(Restart, TwoWayPipe3dIsBitwise) {
  check_case(kPipe, 10, "pipe_twoway_3d");
}

TEST(Restart, TwoWaySettling3dIsBitwise) {
  check_case(kSettling, 12, "settling_3d");
}

/// (e) A head-on JKR pair (and a sphere on an adhesive wall) whose contact forms inside step 20
/// of 40 (dt fixed at 3.5e-8 s, below both automatic bounds; approach 0.1 m/s, touch at 19.4
/// steps): the checkpoint at step 20 holds the onset dipole's owed half (`..._pending`, docs/dem.md
/// "Contact events"), which the restarted run must pay at step 21 as the uninterrupted one does.
const Case kOnsetPair{"dem_jkr_impact.toml",
                      {"particles.time_step.dt=3.5e-8",
                       "particles.init.positions=[4.496605e-5,5e-5,5e-5,5.503395e-5,5e-5,5e-5]",
                       "output.series_every=3.5e-8", "output.vtk=true", "output.every=3.5e-7"}};
const Case kOnsetWall{
    "dem_jkr_wall_impact.toml",
    {"particles.time_step.dt=3.5e-8", "particles.init.positions=[5e-5,5.0679e-6,5e-5]",
     "particles.init.velocities=[0,-0.1,0]", "output.series_every=3.5e-8", "output.vtk=true",
     "output.every=3.5e-7"}};

/// The largest |owed half| in a checkpoint's `…_pending` entries (N).
double max_pending(const io::State& s) {
  double m = 0;
  for (const auto& [name, e] : s.entries())
    if (name.size() >= 8 && name.compare(name.size() - 8, 8, "_pending") == 0)
      for (double v : std::get<std::vector<double>>(e)) m = std::max(m, std::fabs(v));
  return m;
}

TEST(Restart, CheckpointRightAfterAContactOnsetIsBitwise) {
  for (const Case* c : {&kOnsetPair, &kOnsetWall}) {
    TempDir dir("onset");
    ASSERT_EQ(run(*c, 20, 1, dir / "half").rc, kExitOk) << c->deck;
    // The onset happened in the last step before the checkpoint: a half is owed.
    EXPECT_GT(max_pending(io::read_checkpoint(dir / "half/checkpoint.h5")), 0.0) << c->deck;
    ASSERT_EQ(run(*c, 19, 1, dir / "before").rc, kExitOk) << c->deck;
    EXPECT_EQ(max_pending(io::read_checkpoint(dir / "before/checkpoint.h5")), 0.0) << c->deck;
  }
  check_case(kOnsetPair, 40, "jkr_onset_pair");
  check_case(kOnsetWall, 40, "jkr_onset_wall");
}

/// The validation line of a test whose comparisons are bitwise: error 1 when anything failed.
void print_pass_line(const std::string& name, double wall_s, const std::string& extra) {
  test::print_validation(name, ::testing::Test::HasFailure() ? 1.0 : 0.0, wall_s, extra);
}

TEST(Restart, ResultsDoNotDependOnTheThreadCount) {
  // The premise of restarting at another thread count: 1 and 2 threads give the same bits.
  TempDir dir("threads");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run(kDemBox, 300, 1, dir / "t1").rc, kExitOk);
  ASSERT_EQ(run(kDemBox, 300, 2, dir / "t2").rc, kExitOk);
  EXPECT_EQ(run_json_timing(dir / "t1", "threads"), 1);
  EXPECT_EQ(run_json_timing(dir / "t2", "threads"), 2) << "the 2-thread run ran on 1 thread";
  const std::string sd = state_diff(io::read_checkpoint(dir / "t1/checkpoint.h5"),
                                    io::read_checkpoint(dir / "t2/checkpoint.h5"));
  EXPECT_TRUE(sd.empty()) << sd;
  // ... so a run interrupted at 2 threads may continue at 1.
  ASSERT_EQ(run(kDemBox, 150, 2, dir / "half2").rc, kExitOk);
  copy_folder(dir / "half2", dir / "cont1");
  ASSERT_EQ(run(kDemBox, 300, 1, dir / "cont1", dir / "cont1/checkpoint.h5").rc, kExitOk);
  EXPECT_EQ(run_json_timing(dir / "half2", "threads"), 2);
  EXPECT_EQ(run_json_timing(dir / "cont1", "start_step"), 150);
  const std::string sd2 = state_diff(io::read_checkpoint(dir / "t1/checkpoint.h5"),
                                     io::read_checkpoint(dir / "cont1/checkpoint.h5"));
  EXPECT_TRUE(sd2.empty()) << sd2;
  EXPECT_TRUE(output_diff(dir / "t1", dir / "cont1").empty());
  print_pass_line("restart_threads_2_to_1",
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                  "steps=300 checkpoint_step=150");
}

TEST(Restart, StopFlagWritesACheckpointAndTheRestartIsBitwise) {
  // The path a SIGINT/SIGTERM takes, set deterministically: stop after step 137 (not on the
  // series schedule: the row and frame forced there are dropped again by the restart).
  TempDir dir("stop_flag");
  const RunResult full = run(kDemBox, 400, 1, dir / "full");
  ASSERT_EQ(full.rc, kExitOk);
  const RunResult stopped = run(kDemBox, 400, 1, dir / "stop", {}, 137);
  ASSERT_EQ(stopped.rc, kExitInterrupted);
  const std::string json = read_file(dir / "stop/run.json");
  EXPECT_NE(json.find("\"status\": \"interrupted\""), std::string::npos) << json.substr(0, 400);
  EXPECT_NE(json.find("--restart"), std::string::npos);
  EXPECT_EQ(io::read_checkpoint(dir / "stop/checkpoint.h5").integer("loop/step"), 137);
  const std::string series = read_file(dir / "stop/series.csv");
  EXPECT_NE(series.find("\n137,"), std::string::npos) << "the stop step's row is written";
  const RunResult cont = run(kDemBox, 400, 1, dir / "stop", dir / "stop/checkpoint.h5");
  ASSERT_EQ(cont.rc, kExitOk);
  EXPECT_EQ(run_json_timing(dir / "stop", "start_step"), 137) << "the restart began again";
  const std::string sd = state_diff(io::read_checkpoint(dir / "full/checkpoint.h5"),
                                    io::read_checkpoint(dir / "stop/checkpoint.h5"));
  EXPECT_TRUE(sd.empty()) << sd;
  const std::string od = output_diff(dir / "full", dir / "stop");
  EXPECT_TRUE(od.empty()) << od;
  print_pass_line("restart_stop_flag", full.wall_s + stopped.wall_s + cont.wall_s,
                  "steps=400 stopped_at=137");
}

TEST(Restart, PeriodicCheckpointsAndALongerRun) {
  // checkpoint_steps = 50: the checkpoint of step 150 continues a run that is extended from
  // 200 to 300 steps (a restart may extend the end).
  TempDir dir("periodic");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run(kDemBox, 300, 1, dir / "full").rc, kExitOk);
  const std::vector<std::string> periodic{"output.checkpoint_steps=50",
                                          "output.checkpoint_at_end=false"};
  ASSERT_EQ(run(kDemBox, 200, 1, dir / "p", {}, -1, periodic).rc, kExitOk);
  EXPECT_EQ(io::read_checkpoint(dir / "p/checkpoint.h5").integer("loop/step"), 200);
  // a checkpoint taken mid-run, as if the run had crashed after step 150
  ASSERT_EQ(run(kDemBox, 150, 1, dir / "mid", {}, -1, periodic).rc, kExitOk);
  copy_folder(dir / "mid", dir / "cont");
  ASSERT_EQ(run(kDemBox, 300, 1, dir / "cont", dir / "cont/checkpoint.h5").rc, kExitOk);
  EXPECT_EQ(run_json_timing(dir / "cont", "start_step"), 150) << "the restart began again";
  const std::string sd = state_diff(io::read_checkpoint(dir / "full/checkpoint.h5"),
                                    io::read_checkpoint(dir / "cont/checkpoint.h5"));
  EXPECT_TRUE(sd.empty()) << sd;
  EXPECT_TRUE(output_diff(dir / "full", dir / "cont").empty());
  print_pass_line("restart_periodic_checkpoint_longer_run",
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                  "steps=300 checkpoint_step=150");
}

TEST(Restart, APerturbedCheckpointChangesTheResult) {
  // The control of the bitwise tests: one value of the checkpoint (particle 0's v_x, by a
  // relative 1e-6) changed, the continued run must end elsewhere than the uninterrupted one. A
  // restart that ignored its checkpoint (started again, or read nothing of it) ends where the
  // uninterrupted run does and fails here.
  TempDir dir("perturbed");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run(kDemBox, 300, 1, dir / "full").rc, kExitOk);
  ASSERT_EQ(run(kDemBox, 150, 1, dir / "half").rc, kExitOk);
  io::State ck = io::read_checkpoint(dir / "half/checkpoint.h5");
  std::string vx_name;
  for (const auto& [name, e] : ck.entries())
    if (name.size() >= 8 && name.compare(name.size() - 8, 8, "store/vx") == 0) vx_name = name;
  ASSERT_FALSE(vx_name.empty()) << "no particle velocity entry in the checkpoint";
  std::vector<double> vx = ck.get<double>(vx_name);
  ASSERT_FALSE(vx.empty());
  ASSERT_NE(vx[0], 0.0);
  vx[0] *= 1 + 1e-6;
  ck.put(vx_name, vx);
  copy_folder(dir / "half", dir / "cont");
  io::write_checkpoint(dir / "cont/checkpoint.h5", ck);
  ASSERT_EQ(run(kDemBox, 300, 1, dir / "cont", dir / "cont/checkpoint.h5").rc, kExitOk);
  EXPECT_EQ(run_json_timing(dir / "cont", "start_step"), 150);
  const io::State a = io::read_checkpoint(dir / "full/checkpoint.h5");
  const io::State b = io::read_checkpoint(dir / "cont/checkpoint.h5");
  EXPECT_FALSE(state_diff(a, b).empty()) << "the perturbed checkpoint continued to the same end";
  const std::string x_name = vx_name.substr(0, vx_name.size() - 2) + "x";
  EXPECT_NE(a.get<double>(x_name), b.get<double>(x_name)) << "the positions are the same";
  print_pass_line("restart_perturbed_checkpoint_differs",
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                  fmt::format("steps=300 checkpoint_step=150 perturbed={}[0]", vx_name));
}

TEST(Restart, UnusableCheckpointsAreRefused) {
  TempDir dir("refuse");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run(kDemBox, 40, 1, dir / "a").rc, kExitOk);
  const fs::path ck = dir / "a/checkpoint.h5";
  // another deck: a physics key differs (the message names it)
  testing::internal::CaptureStderr();
  EXPECT_EQ(run(kDemBox, 80, 1, dir / "b", ck, -1, {"particles.restitution=0.6"}).rc, kExitDeck);
  std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("another deck"), std::string::npos) << err;
  EXPECT_NE(err.find("particles.restitution"), std::string::npos) << err;
  EXPECT_NE(err.find(ck.string()), std::string::npos) << err;
  // [output] and the length may change
  EXPECT_EQ(run(kDemBox, 80, 1, dir / "c", ck, -1, {"output.series_every=2e-6"}).rc, kExitOk);
  // and analysis.crossing_events (an added table: a checkpoint of a binary before the key, or
  // of a run without the events, continues with them)
  {
    ASSERT_EQ(run(kPaper2d, 4, 1, dir / "p").rc, kExitOk);
    std::vector<std::string> ev = kPaper2d.sets;
    ev.insert(ev.end(), {"simulation.steps=8", "analysis.crossing_events=true"});
    EXPECT_EQ(scene::restart_mismatch(
                  scene::Deck::from_file(input(kPaper2d.deck), scene::full_schema(), ev),
                  dir / "p/checkpoint.h5"),
              "");
  }
  // beyond the end: refused; at the end: nothing to do
  EXPECT_EQ(run(kDemBox, 20, 1, dir / "d", ck).rc, kExitDeck);
  EXPECT_EQ(run(kDemBox, 40, 1, dir / "e", ck).rc, kExitOk);
  EXPECT_FALSE(fs::exists(dir / "e")) << "nothing to do: nothing written";
  // a real checkpoint cut to half its size
  fs::copy_file(ck, dir / "half.h5");
  fs::resize_file(dir / "half.h5", fs::file_size(ck) / 2);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run(kDemBox, 80, 1, dir / "f", dir / "half.h5").rc, kExitDeck);
  err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("truncated"), std::string::npos) << err;
  EXPECT_NE(err.find("half.h5"), std::string::npos) << err;
  // `lbdem check --restart`
  std::vector<std::string> sets = kDemBox.sets;
  sets.push_back("simulation.steps=80");
  const scene::Deck same = scene::Deck::from_file(input(kDemBox.deck), scene::full_schema(), sets);
  EXPECT_EQ(scene::restart_mismatch(same, ck), "");
  sets.push_back("particles.restitution=0.6");
  const scene::Deck other = scene::Deck::from_file(input(kDemBox.deck), scene::full_schema(), sets);
  const std::string why = scene::restart_mismatch(other, ck);
  EXPECT_NE(why.find("particles.restitution: checkpoint has 0.5, this deck 0.6"), std::string::npos)
      << why;
  // A checkpoint of a binary before particles.contact.locate_events and damping_velocity (no
  // such lines in its fingerprint): named with the value that continues it as written.
  io::State old = io::read_checkpoint(ck);
  std::istringstream lines(old.string("meta/deck_physics"));
  std::string phys, l;
  while (std::getline(lines, l))
    if (l.rfind("particles.contact.locate_events", 0) != 0 &&
        l.rfind("particles.contact.damping_velocity", 0) != 0)
      phys += l + "\n";
  old.put_string("meta/deck_physics", phys);
  io::write_checkpoint(dir / "old.h5", old);
  const std::string why_old = scene::restart_mismatch(same, dir / "old.h5");
  EXPECT_NE(why_old.find("particles.contact.locate_events: checkpoint has no value (written "
                         "before the key; --set particles.contact.locate_events=false"),
            std::string::npos)
      << why_old;
  EXPECT_NE(why_old.find("--set particles.contact.damping_velocity=half_step"), std::string::npos)
      << why_old;
  std::vector<std::string> legacy = kDemBox.sets;
  legacy.insert(legacy.end(), {"simulation.steps=80", "particles.contact.locate_events=false",
                               "particles.contact.damping_velocity=half_step"});
  EXPECT_EQ(scene::restart_mismatch(
                scene::Deck::from_file(input(kDemBox.deck), scene::full_schema(), legacy),
                dir / "old.h5"),
            "");
  // A two-way checkpoint of a binary whose coupling.interval = auto took one fluid step per loop
  // step over a live fluid (now: several with drag_update = fluid_step): its loop step differs
  // from this deck's, so it is refused with the --set that continues it, and that --set works.
  {
    Case held = kPipe;
    // d = 20 µm: τp/2 = 29 µs, several fluid steps (auto's two-way bound; at 10 µm it is 1)
    held.sets.insert(held.sets.end(),
                     {"coupling.drag_update=\"fluid_step\"", "particles.diameter=2e-5"});
    ASSERT_EQ(run(held, 4, 1, dir / "g").rc, kExitOk);
    io::State two = io::read_checkpoint(dir / "g/checkpoint.h5");
    std::vector<std::string> hs = held.sets;
    hs.push_back("simulation.steps=40");
    const scene::Deck now = scene::Deck::from_file(input(held.deck), scene::full_schema(), hs);
    const scene::Scene sc = scene::build_scene(now);
    const long iv = sc.coupling->loop_interval();
    ASSERT_GT(iv, 1) << "auto takes several fluid steps here";
    const double fluid_dt = sc.dt / double(iv);
    two.put_scalar("loop/time", 4 * fluid_dt);  // 4 loop steps of one fluid step each
    io::write_checkpoint(dir / "old_interval.h5", two);
    const std::string why_iv = scene::restart_mismatch(now, dir / "old_interval.h5");
    EXPECT_NE(why_iv.find("--set coupling.interval=1 continues it"), std::string::npos) << why_iv;
    hs.push_back("coupling.interval=1");
    EXPECT_EQ(
        scene::restart_mismatch(scene::Deck::from_file(input(held.deck), scene::full_schema(), hs),
                                dir / "old_interval.h5"),
        "");
    // and the real checkpoint continues at the deck's own interval
    EXPECT_EQ(scene::restart_mismatch(now, dir / "g/checkpoint.h5"), "");
  }
  print_pass_line("restart_unusable_checkpoints_refused",
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                  "cases=deck,beyond_end,at_end,truncated,legacy_keys,legacy_interval");
}

}  // namespace
}  // namespace lbdem::restart_test
