// The time loop of design.md: builds the modules a deck names and runs them.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "lbdem/core/diagnostics.hpp"
#include "lbdem/scene/deck.hpp"

namespace lbdem::scene {

/// Every key lbdem knows: [simulation], [geometry], [output] and the modules compiled in.
const Schema& full_schema();

struct RunOptions {
  std::filesystem::path out_dir;  ///< default: out/<deck stem>
  int threads = 0;                ///< 0: OpenMP default
  bool progress = true;           ///< print the progress line
};

/// `lbdem check`: derived numbers and warnings, nothing allocated. Throws DeckError.
Report check(const Deck& deck);
/// `lbdem run`: returns a process exit code (kExitOk, kExitRefused, kExitWatchdog, ...).
int run(const Deck& deck, const RunOptions& options);

}  // namespace lbdem::scene
