// Internal helpers of the solver's translation units (dem_solver.cpp, multirate.cpp): how the
// DEM opens its thread team, and the clock of its phase timers.
#pragma once
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstddef>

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

/// Chunk of the pair sweep's `schedule(dynamic, …)` over n particles in the calling team: about
/// 16 chunks per thread, at least 64 particles each (one atomic increment per chunk; with fewer
/// particles per chunk the threads wrote the same cache lines of the per-pair and per-particle
/// arrays at the chunk boundaries and lost more than the balance gained).
inline std::size_t sweep_chunk(std::size_t n) {
  const auto nt = static_cast<std::size_t>(omp_get_num_threads());
  return std::max<std::size_t>(64, n / (16 * nt));
}

}  // namespace lbdem::dem::detail
