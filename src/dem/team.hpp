// Internal helpers of the solver's translation units (dem_solver.cpp, multirate.cpp): how the
// DEM opens its thread team, and the clock of its phase timers.
#pragma once
#include <chrono>

namespace lbdem::dem::detail {

using Clock = std::chrono::steady_clock;
inline double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// Run f() on a team of `team` threads, or on the calling thread alone without opening a
/// parallel region (team ≤ 1). f holds orphaned worksharing (`omp for`, `single`, `master`):
/// outside a parallel region it has no barrier at all, while libgomp's team of one (a
/// `parallel if (false)`) pays a futex system call at every barrier: perf showed 40 % of a
/// 2-particle step in libgomp and 25 % in system calls.
template <class F>
inline void run_team(int team, F&& f) {
  if (team > 1) {
#pragma omp parallel num_threads(team)
    f();
  } else {
    f();
  }
}

}  // namespace lbdem::dem::detail
