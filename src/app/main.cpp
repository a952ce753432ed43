// lbdem command line: check | run | bench | keys.
//
// Exit codes (core/error.hpp):
//   0  ok (a run that reached its end, a check that passed)
//   1  unexpected error (I/O, internal)
//   2  invalid deck or command line; a checkpoint that cannot be used for --restart (missing,
//      truncated or corrupt, another format version, written by another deck, beyond the end)
//   3  refused: settings outside the stable/valid range, the run did not start
//   4  watchdog: the run went unstable and was stopped (last frame written)
//   5  interrupted: SIGINT/SIGTERM; the current step completed, series.csv, a last frame and a
//      checkpoint were written (run.json status "interrupted"): continue with --restart
#include <fmt/format.h>
#include <omp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <optional>
#include <string_view>

#include "lbdem/core/build_id.hpp"
#include "lbdem/core/error.hpp"
#include "lbdem/core/stop.hpp"
#include "lbdem/scene/registry.hpp"
#include "lbdem/scene/simulation.hpp"

using namespace lbdem;

namespace {

int do_check(const std::string& deck_path, const std::vector<std::string>& sets,
             const std::string& restart) {
  const scene::Deck deck = scene::Deck::from_file(deck_path, scene::full_schema(), sets);
  const Report r = scene::check(deck);
  fmt::print("lbdem check {}\n", deck_path);
  for (const auto& d : r.derived)
    fmt::print("  {:<38} {:>14.6g} {:<6}{}\n", d.name, d.value, d.unit,
               d.note.empty() ? "" : "  (" + d.note + ")");
  int warnings = 0;
  for (const auto& d : r.diagnostics) {
    const bool refuse = d.level == Diagnostic::Level::kRefuse;
    warnings += d.level == Diagnostic::Level::kWarning;
    fmt::print(refuse ? stderr : stdout, "{}: {}: {}\n",
               refuse                                   ? "REFUSED"
               : d.level == Diagnostic::Level::kWarning ? "warning"
                                                        : "note",
               d.key, d.message);
  }
  if (r.refused()) {
    fmt::print(stderr, "lbdem check: refused — this deck would not run\n");
    return kExitRefused;
  }
  if (!restart.empty()) {
    const std::string why = scene::restart_mismatch(deck, restart);
    if (!why.empty()) {
      fmt::print(stderr, "REFUSED: --restart: {}\n", why);
      return kExitDeck;
    }
    fmt::print("restart: {} fits this deck\n", restart);
  }
  fmt::print("lbdem check: ok ({} warning{})\n", warnings, warnings == 1 ? "" : "s");
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  // `lbdem run`: from here on a signal sets the stop flag (run() reads it) instead of killing
  std::optional<scene::SignalScope> signals;
  if (argc > 1 && std::string_view(argv[1]) == "run") signals.emplace();
  CLI::App app{"lbdem: lattice Boltzmann + DEM for particle-laden microflows"};
  app.set_version_flag("--version",
                       std::string("lbdem ") + LBDEM_VERSION + " (build " + build_id() + ")");
  app.require_subcommand(1);

  std::string deck_path;
  std::vector<std::string> sets;
  auto* check = app.add_subcommand("check", "validate a deck and print derived numbers; no run");
  check->add_option("deck", deck_path, "TOML deck")->required()->check(CLI::ExistingFile);
  check->add_option("--set", sets, "override a key: --set fluid.tau=0.8 (repeatable)");
  std::string check_restart;
  check->add_option("--restart", check_restart, "also say whether this checkpoint fits the deck");

  scene::RunOptions ropt;
  bool quiet = false;
  auto* run = app.add_subcommand("run", "run a deck");
  run->add_option("deck", deck_path, "TOML deck")->required()->check(CLI::ExistingFile);
  run->add_option("--set", sets, "override a key: --set fluid.tau=0.8 (repeatable)");
  run->add_option("--threads", ropt.threads, "OpenMP threads (default: OMP_NUM_THREADS/all)")
      ->check(CLI::Range(1, 4096));
  run->add_option("--out", ropt.out_dir, "output folder (default: out/<deck name>)");
  run->add_flag("--quiet", quiet, "no progress line");
  run->add_option("--restart", ropt.restart,
                  "continue from a checkpoint written by this deck (simulation.end_time/steps and "
                  "[output] may change)");

  BenchOptions bopt;
  std::string what;
  auto* bench = app.add_subcommand(
      "bench",
      "benchmarks: MLUPS vs bandwidth roofline, particle-steps/s, coupled step, time to solution");
  std::vector<std::string> bench_names;
  for (const auto& b : scene::bench_registry()) bench_names.push_back(b.name);
  bench->add_option("what", what, "fluid | dem | coupled | analysis | channel")
      ->required()
      ->check(CLI::IsMember(bench_names));
  bench->add_flag("--json", bopt.json, "one JSON object per line");
  bench->add_flag("--quick", bopt.quick, "small sizes (smoke test)");
  bench->add_option("--threads", bopt.threads, "thread counts to run (default: 1 2)");
  bench->add_option("--set", bopt.sets,
                    "KEY=VALUE override of the bench's deck (channel), e.g. "
                    "particles.time_step.multirate=false");
  bench->add_option("--state", bopt.states,
                    "channel: a checkpoint of a late state (tools/bench_states.sh makes "
                    "aggregated.h5 and clogged.h5), restarted with its own deck and timed "
                    "(repeatable; the state is named by the file's stem)");
  bench->add_option("--state-steps", bopt.state_steps,
                    "channel: loop steps of each --state slice (default 200)");

  auto* keys = app.add_subcommand("keys", "print the reference of every deck key (Markdown)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitDeck;
  }

  try {
    if (*check) return do_check(deck_path, sets, check_restart);
    if (*run) {
      ropt.progress = !quiet;
      // More threads than this share cores for nothing, and each costs a stack (thread
      // creation fails under a memory limit, and libgomp then exits without a word).
      const int max_threads = std::max(64, 4 * omp_get_num_procs());
      if (ropt.threads > max_threads) {
        fmt::print(stderr,
                   "lbdem: --threads: {} is more than {} (4 × the {} processors, at least 64): "
                   "give at most {}\n",
                   ropt.threads, max_threads, omp_get_num_procs(), max_threads);
        return kExitDeck;
      }
      if (run->count("--out") > 0 && ropt.out_dir.empty()) {
        fmt::print(stderr,
                   "lbdem: --out: the output folder is empty: give a folder, or leave --out out "
                   "for out/<deck name>\n");
        return kExitDeck;
      }
      const scene::Deck deck = scene::Deck::from_file(deck_path, scene::full_schema(), sets);
      return scene::run(deck, ropt);
    }
    if (*bench) {
      for (const auto& b : scene::bench_registry())
        if (b.name == what && b.compiled) return b.run(bopt);
      fmt::print(stderr, "lbdem bench: the module of '{}' was not built\n", what);
      return kExitFailure;
    }
    if (*keys) {
      fmt::print("{}", scene::full_schema().markdown());
      return kExitOk;
    }
  } catch (const StopRequested& e) {  // a signal before the run's own set-up began
    fmt::print(stderr, "lbdem: {}; nothing was written\n", e.what());
    return kExitInterrupted;
  } catch (const DeckError& e) {
    fmt::print(stderr, "lbdem: deck error: {}\n", e.what());
    return kExitDeck;
  } catch (const RefusedError& e) {
    fmt::print(stderr, "lbdem: refused: {}\n", e.what());
    return kExitRefused;
  } catch (const WatchdogError& e) {
    fmt::print(stderr, "lbdem: watchdog: {}\n", e.what());
    return kExitWatchdog;
  } catch (const std::exception& e) {
    fmt::print(stderr, "lbdem: error: {}\n", e.what());
    return kExitFailure;
  }
  return kExitFailure;
}
