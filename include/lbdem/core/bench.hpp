// Options shared by `lbdem bench fluid` and `lbdem bench dem`.
#pragma once
#include <string>
#include <vector>

namespace lbdem {

struct BenchOptions {
  bool json = false;               ///< one JSON object per line instead of a table
  bool quick = false;              ///< small sizes, few steps (smoke test in CI)
  std::vector<int> threads{1, 2};  ///< thread counts to run
  std::vector<std::string> sets;   ///< deck overrides KEY=VALUE (benches that run a deck)
  /// channel: checkpoints of late states (`tools/bench_states.sh`), each restarted with the deck
  /// it carries and timed over a slice; the state's name is the file's stem (aggregated, ...)
  std::vector<std::string> states;
  long state_steps = 0;  ///< loop steps of each state slice (0: the bench's default)
};

}  // namespace lbdem
