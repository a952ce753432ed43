// SIGTERM to a running `lbdem run` (the binary, as a child process): the current step completes,
// series.csv, a last frame and a checkpoint are written, run.json says "interrupted" and the
// exit code is kExitInterrupted; the restart from that checkpoint ends bitwise where the
// uninterrupted run ends, whatever step the signal arrived in.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <csignal>
#include <thread>

#include "../validation_line.hpp"
#include "restart_case.hpp"

namespace lbdem::restart_test {
namespace {

const Case kDemBox{"dem_box_agglomeration.toml",
                   {"particles.init.velocity_rms=0.1", "particles.neighbor.skin=2e-7",
                    "output.series_every=1e-6", "output.every=2e-5"}};

/// Start `lbdem run` with stdout/stderr into files of `dir`; returns the child's pid.
pid_t spawn_lbdem(const std::vector<std::string>& args, const fs::path& dir) {
  std::vector<std::string> argv{LBDEM_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  const std::string out = (dir / "child.out").string(), err = (dir / "child.err").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::FILE* o = std::freopen(out.c_str(), "w", stdout);
    std::FILE* e = std::freopen(err.c_str(), "w", stderr);
    (void)o, (void)e;
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    ::execv(cargv[0], cargv.data());
    std::_Exit(127);
  }
  return pid;
}

TEST(RestartSignal, SigtermWritesACheckpointAndTheRestartIsBitwise) {
  const long n = 4000;
  TempDir dir("sigterm");
  const fs::path run_dir = dir / "run";
  std::vector<std::string> args{
      "run", input(kDemBox.deck).string(), "--threads", "1", "--quiet", "--out", run_dir.string()};
  for (const auto& s : kDemBox.sets) args.insert(args.end(), {"--set", s});
  args.insert(args.end(), {"--set", fmt::format("simulation.steps={}", n)});
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = spawn_lbdem(args, dir / "");
  ASSERT_GT(pid, 0);
  // series.csv appears once the loop is about to start (its first row, step 0).
  while (!fs::exists(run_dir / "series.csv") &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the child died of a signal: the handler did not catch it";
  ASSERT_EQ(WEXITSTATUS(status), kExitInterrupted)
      << read_file(dir / "child.err") << "\n(exit 0: the run finished before the signal came)";
  const std::string err = read_file(dir / "child.err");
  EXPECT_NE(err.find("stopped by SIGTERM"), std::string::npos) << err;
  const std::string json = read_file(run_dir / "run.json");
  EXPECT_NE(json.find("\"status\": \"interrupted\""), std::string::npos);

  const long k = io::read_checkpoint(run_dir / "checkpoint.h5").integer("loop/step");
  EXPECT_GT(k, 0);
  EXPECT_LT(k, n);
  const std::string series = read_file(run_dir / "series.csv");
  const auto last_row = series.substr(series.rfind('\n', series.size() - 2) + 1);
  EXPECT_EQ(last_row.substr(0, last_row.find(',')), std::to_string(k))
      << "series.csv ends with the row of the step the signal stopped";

  // Continue in place, as a user would, and compare with the uninterrupted run.
  ASSERT_EQ(run(kDemBox, n, 1, run_dir, run_dir / "checkpoint.h5").rc, kExitOk);
  ASSERT_EQ(run(kDemBox, n, 1, dir / "full").rc, kExitOk);
  const std::string sd = state_diff(io::read_checkpoint(dir / "full/checkpoint.h5"),
                                    io::read_checkpoint(run_dir / "checkpoint.h5"));
  EXPECT_TRUE(sd.empty()) << "stopped at step " << k << ":" << sd;
  const std::string od = output_diff(dir / "full", run_dir);
  EXPECT_TRUE(od.empty()) << "stopped at step " << k << ":" << od;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  test::print_validation("restart_sigterm", HasFailure() ? 1.0 : 0.0, wall,
                         fmt::format("steps={} stopped_at={}", n, k));
}

}  // namespace
}  // namespace lbdem::restart_test
