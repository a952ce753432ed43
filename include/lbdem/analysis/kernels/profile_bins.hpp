// Profile bins (physics.md §7, the paper's Fig. 8): n equal bins over [lo, hi] of a cross-stream
// coordinate (y, or the radial distance r), with per-bin sums and sample counts of one or more
// values. Sums and counts, not means, are kept so that windows (and restarts) merge exactly:
// the mean of a bin is sum/count at output time. Pure: no deck, no I/O.
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

namespace lbdem::analysis {

struct ProfileBins {
  int n = 40;
  double lo = 0, hi = 1;

  /// Bin of coordinate s: floor((s − lo)/(hi − lo)·n); s = hi belongs to the last bin; −1
  /// outside [lo, hi] (and for NaN).
  int bin(double s) const {
    if (!(s >= lo && s <= hi)) return -1;
    const int b = static_cast<int>((s - lo) / (hi - lo) * n);
    return b >= n ? n - 1 : b;
  }
  double width() const { return (hi - lo) / n; }
  double centre(int b) const { return lo + (b + 0.5) * (hi - lo) / n; }
};

/// Per-bin sums of `values` quantities and sample counts (bin-major: sum[b·values + q]).
struct BinSums {
  int values = 1;
  std::vector<double> sum;
  std::vector<std::int64_t> count;

  void resize(int bins, int nvalues) {
    values = nvalues;
    sum.assign(static_cast<std::size_t>(bins) * static_cast<std::size_t>(nvalues), 0.0);
    count.assign(static_cast<std::size_t>(bins), 0);
  }
  int bins() const { return static_cast<int>(count.size()); }
  void clear() {
    for (auto& s : sum) s = 0;
    for (auto& c : count) c = 0;
  }
  /// One sample in bin b (b < 0: ignored); v has `values` entries.
  void add(int b, const double* v) {
    if (b < 0) return;
    double* s = sum.data() + static_cast<std::size_t>(b) * static_cast<std::size_t>(values);
    for (int q = 0; q < values; ++q) s[q] += v[q];
    ++count[static_cast<std::size_t>(b)];
  }
  /// One sample of a single-quantity set (values == 1).
  void add(int b, double v) {
    if (b < 0) return;
    sum[static_cast<std::size_t>(b)] += v;
    ++count[static_cast<std::size_t>(b)];
  }
  /// Add another set of sums of the same shape (a window, a step's samples) bin by bin.
  void merge(const BinSums& o) {
    for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += o.sum[i];
    for (std::size_t i = 0; i < count.size(); ++i) count[i] += o.count[i];
  }
  /// Mean of quantity q in bin b; NaN for an empty bin.
  double mean(int b, int q = 0) const {
    const auto c = count[static_cast<std::size_t>(b)];
    return c ? sum[static_cast<std::size_t>(b) * static_cast<std::size_t>(values) +
                   static_cast<std::size_t>(q)] /
                   double(c)
             : std::numeric_limits<double>::quiet_NaN();
  }
  /// Ratio of the sums of quantities q and r in bin b (a weighted mean Σ w u / Σ w); NaN for 0/0.
  double ratio(int b, int q, int r) const {
    const std::size_t o = static_cast<std::size_t>(b) * static_cast<std::size_t>(values);
    const double den = sum[o + static_cast<std::size_t>(r)];
    return den != 0 ? sum[o + static_cast<std::size_t>(q)] / den
                    : std::numeric_limits<double>::quiet_NaN();
  }
};

}  // namespace lbdem::analysis
