// What a checkpoint says about the run that wrote it (meta/ entries) and the checks a restart
// makes before it loads anything (restart.cpp). Private to lbdem_scene.
#pragma once
#include <csignal>
#include <filesystem>
#include <string>

#include "lbdem/io/state.hpp"
#include "lbdem/scene/deck.hpp"

namespace lbdem::scene {
struct Scene;
}

namespace lbdem::scene::detail {

/// meta/deck_physics (deck_physics()), meta/deck_fingerprint (its checksum, hex),
/// meta/deck_resolved (the resolved deck as TOML), meta/lbdem_version.
void put_meta(io::State& s, const Deck& deck);

/// Throw io::StateError naming `file` when the checkpoint was written by another deck (the
/// differing keys listed) or has no meta/ entries.
void check_meta(const io::State& s, const Deck& deck, const std::filesystem::path& file);

/// The loop step a checkpoint was written after (loop/step).
long checkpoint_step(const io::State& s);
/// The checkpoint's loop step (loop/time over loop/step) must be this scene's: a checkpoint of a
/// run whose coupling interval differed (auto chose 1 over a live fluid before lbdem took
/// coupling intervals there) would otherwise continue at the wrong time. Throws StateError
/// naming the --set that continues it.
void check_loop_step(const io::State& s, const Scene& scene, const std::filesystem::path& file);

/// SIGINT and SIGTERM set a flag (nothing else happens in the handler) while one of these
/// lives; a second signal writes the kill record (set_kill_record) and ends the process by the
/// default action; the previous handlers come back when it goes.
/// run.json as a second signal leaves it ("" clears it): written by the handler before the
/// process dies, so that the folder does not say "running" after the run ended.
void set_kill_record(const std::filesystem::path& run_json, std::string text);

class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  /// The signal that arrived (SIGINT, SIGTERM), or 0.
  static int received();

 private:
  struct sigaction old_int_ {
  }, old_term_{};
};

}  // namespace lbdem::scene::detail
