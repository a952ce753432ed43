// The bandwidth meter on small arrays: plausible, finite numbers for 1 and 2 threads.
// (The published figures use >= 1 GiB arrays: `lbdem bench`.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>

#include "lbdem/core/bandwidth.hpp"

namespace lbdem {
namespace {

TEST(Bandwidth, SmallArraysGivePlausibleNumbers) {
  for (const int threads : {1, 2}) {
    // 32 MiB per array: larger than any L3 of a 2-core slice, small enough for a unit test.
    const BandwidthResult r = measure_bandwidth(threads, std::size_t(32) << 20, 2);
    EXPECT_TRUE(std::isfinite(r.copy_gbs) && std::isfinite(r.triad_gbs));
    EXPECT_GT(r.copy_gbs, 0.1) << threads << " threads";
    EXPECT_GT(r.triad_gbs, 0.1) << threads << " threads";
    EXPECT_LT(r.best_gbs(), 1e4) << threads << " threads";  // 10 TB/s: a broken timer
    EXPECT_EQ(r.best_gbs(), std::max(r.copy_gbs, r.triad_gbs));
  }
}

TEST(Bandwidth, OddSizesAndThreadCountsWork) {
  // Not a multiple of the vector width, and more threads than cores.
  const BandwidthResult r = measure_bandwidth(3, 1000 * 8 + 24, 1);
  EXPECT_GT(r.copy_gbs, 0.0);
  EXPECT_GT(r.triad_gbs, 0.0);
}

}  // namespace
}  // namespace lbdem
