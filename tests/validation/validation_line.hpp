// The one line per validation row that tools/validation_report.py collects from the test logs:
// VALIDATION case=<name> error=<e> wall_s=<t> [k=v ...].
#pragma once
#include <fmt/format.h>

#include <cstdio>
#include <string>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace lbdem::test {

inline void print_validation(const std::string& name, double error, double wall_s,
                             const std::string& extra = {}) {
  fmt::print("VALIDATION case={} error={:.6g} wall_s={:.4g}{}{}\n", name, error, wall_s,
             extra.empty() ? "" : " ", extra);
  std::fflush(stdout);
}

/// Threads of a parallel region opened now (what the code's own `omp parallel` loops get at the
/// current omp_set_num_threads): a 1-vs-2-thread test checks that its 2-thread run had 2.
inline int openmp_team() {
  int n = 1;
#ifdef _OPENMP
#pragma omp parallel
  {
#pragma omp single
    n = omp_get_num_threads();
  }
#endif
  return n;
}

}  // namespace lbdem::test
