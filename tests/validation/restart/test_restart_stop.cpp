// A run stopped by the stop flag between scheduled outputs (SIGTERM's path) and continued in its
// own folder is the uninterrupted run in every file of the folder (issue 19, item 6): the
// checkpoint entry by entry, and series.csv, run.pvd, the frames, the analysis tables
// (aggregates, crossings, profiles, pressure, fluid_profile) and deck.resolved.toml byte for
// byte — at 1 and 2 threads, one-way with [analysis] (the paper's 2D channel) and two-way with
// and without [analysis] (the 3D pipe). The forced frame at the stop adds rows to
// fluid_profile.csv that the uninterrupted run never writes: the restart must drop them.
#include <gtest/gtest.h>

#include "../validation_line.hpp"
#include "restart_case.hpp"

namespace lbdem::restart_test {
namespace {

/// The paper's quick 2D case (inlet, injection, freeze wall, analysis with a fluid profile).
const Case kPaper2d{"paper/quick/2d_A4.toml",
                    {"particles.init.mode=\"random\"", "particles.init.solid_fraction=0.1",
                     "analysis.start=0", "analysis.every=5e-6", "particles.neighbor.skin=2e-7",
                     "output.series_every=2.5e-5", "output.every=2.5e-4"}};
/// The same at the paper's stiffness and a dense fill: contacts form within the run and the
/// implicit aggregates (islands) and the coupling interval (auto: 9 fluid steps) are used.
Case paper2d_islands() {
  Case c = kPaper2d;
  c.sets.insert(c.sets.end(),
                {"particles.init.solid_fraction=0.3", "particles.effective_modulus=6.5e6"});
  return c;
}
/// The two-way pipe, short, with random particle velocities.
const Case kPipe{"pipe_twoway_3d.toml",
                 {"geometry.length=2.5e-4", "coupling.initial_velocity=deck",
                  "particles.init.velocity_rms=0.05", "particles.init.solid_fraction=0.03",
                  "particles.neighbor.skin=2e-7", "output.series_every=1e-5", "output.every=2e-5"}};

Case with_analysis(Case c) {
  c.sets.insert(c.sets.end(),
                {"analysis.start=0", "analysis.profile_mode=\"radial\"",
                 "analysis.planes=[0.25, 0.5, 0.75]", "analysis.fluid_profile_at=0.5"});
  return c;
}

/// n steps uninterrupted against a run stopped after step k (off the output schedule) and
/// continued to n in its own folder. Returns the wall time.
double check_stop(const Case& c, long n, long k, int threads, const std::string& tag) {
  TempDir dir(tag + "_t" + std::to_string(threads));
  const RunResult full = run(c, n, threads, dir / "full");
  EXPECT_EQ(full.rc, kExitOk) << c.deck;
  const RunResult stop = run(c, n, threads, dir / "run", {}, k);
  EXPECT_EQ(stop.rc, kExitInterrupted) << c.deck;
  EXPECT_EQ(io::read_checkpoint(dir / "run/checkpoint.h5").integer("loop/step"), k);
  const RunResult cont = run(c, n, threads, dir / "run", dir / "run/checkpoint.h5");
  EXPECT_EQ(cont.rc, kExitOk) << c.deck;
  const std::string sd = state_diff(io::read_checkpoint(dir / "full/checkpoint.h5"),
                                    io::read_checkpoint(dir / "run/checkpoint.h5"));
  EXPECT_TRUE(sd.empty()) << c.deck << " at " << threads << " thread(s):" << sd;
  const std::string od = output_diff(dir / "full", dir / "run");
  EXPECT_TRUE(od.empty()) << c.deck << " at " << threads << " thread(s):" << od;
  EXPECT_GE(compared_files(dir / "full"), 4u);
  // the runs ran at the thread count asked, and the continued one from the checkpoint's step
  EXPECT_EQ(run_json_timing(dir / "run", "threads"), threads);
  EXPECT_EQ(run_json_timing(dir / "run", "start_step"), k);
  return full.wall_s + stop.wall_s + cont.wall_s;
}

void check_case(const Case& c, long n, long k, const std::string& tag, bool analysis) {
  double wall = 0;
  for (int threads : {1, 2}) wall += check_stop(c, n, k, threads, tag);
  TempDir dir(tag + "_files");
  if (analysis) {
    ASSERT_EQ(run(c, 2, 1, dir / "r").rc, kExitOk);
    for (const char* f :
         {"aggregates.csv", "crossings.csv", "profiles.csv", "pressure.csv", "fluid_profile.csv"})
      EXPECT_TRUE(fs::exists(dir / "r" / f)) << f;
  }
  // error: 1 when any entry, row or file differs (bitwise comparison), else 0
  test::print_validation("restart_stop_" + tag, ::testing::Test::HasFailure() ? 1.0 : 0.0, wall,
                         fmt::format("steps={} stopped_at={} threads=1,2", n, k));
}

TEST(RestartStop, PaperChannelWithAnalysisEveryFileBitwise) {
  // frames every 100 steps (2.5e-4 s / 2.5e-6 s), stopped at 150: the forced frame's profile
  // rows are in the stopped run's fluid_profile.csv, and not in the uninterrupted one's
  check_case(kPaper2d, 300, 150, "paper2d", true);
}

TEST(RestartStop, PaperChannelWithIslandsEveryFileBitwise) {
  // 300 loop steps of 9 fluid steps; 140 contacts at the end, 3 % of the particle-steps in
  // island steps (run.json of the uninterrupted run)
  check_case(paper2d_islands(), 300, 150, "paper2d_islands", true);
}

TEST(RestartStop, TwoWayPipeEveryFileBitwise) {
  check_case(kPipe, 16, 9, "pipe", false);
}

TEST(RestartStop, TwoWayPipeWithAnalysisEveryFileBitwise) {
  check_case(with_analysis(kPipe), 16, 9, "pipe_analysis", true);
}

}  // namespace
}  // namespace lbdem::restart_test
