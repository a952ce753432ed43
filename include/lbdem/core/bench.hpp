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
};

}  // namespace lbdem
