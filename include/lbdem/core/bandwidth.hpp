// This machine's memory bandwidth, measured in the same run as a benchmark (roofline).
#pragma once
#include <cstddef>

namespace lbdem {

struct BandwidthResult {
  double copy_gbs = 0;   ///< best copy a[i] = b[i]   (bytes read + bytes written) / s / 1e9
  double triad_gbs = 0;  ///< best triad a[i] = b[i] + s·c[i]
  double best_gbs() const { return copy_gbs > triad_gbs ? copy_gbs : triad_gbs; }
};

/// Copy and triad kernels with non-temporal (streaming) stores over arrays of at least
/// `bytes_per_array` bytes each (≥ 1 GiB for the published figures), OpenMP over `threads`
/// threads, best of `repeats` runs each.
BandwidthResult measure_bandwidth(int threads, std::size_t bytes_per_array = std::size_t(1) << 30,
                                  int repeats = 5);

}  // namespace lbdem
