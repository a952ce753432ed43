// Plane crossings of free aggregates (physics.md §7, the paper's Eq. 11). At every analysis step,
// for each aggregate S without a wall particle: its centre of mass now, X_now, and the centre of
// mass of the same member set at the previous analysis step, X_prev = X_now − Σ m_i Δx_i / Σ m_i
// (Δx_i the displacement of member i since then; periodic x: the minimum image, i.e. the
// unwrapped displacement). X_prev < x_k ≤ X_now adds one count of size |S| to plane k,
// X_now < x_k ≤ X_prev subtracts one (and counts a backward crossing).
//  - An aggregate with a member that did not exist at the previous step (just injected) is
//    skipped for that step (counted in `skipped_new`).
//  - Ambiguous (merge/split at a plane): the aggregate's members came from previous components
//    B_j other than S itself (a merge, or a split off a larger one), and the previous centres of
//    mass of the B_j and X_prev do not all lie on the same side of x_k (side: x ≥ x_k). Such an
//    event is counted in `ambiguous` for plane k and is not counted as a crossing there.
// Vertices are the particles in ascending id order (aggregates.hpp). Pure: no deck, no I/O.
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>

#include "lbdem/analysis/kernels/aggregates.hpp"

namespace lbdem::analysis {

struct CrossingConfig {
  std::vector<double> planes;  ///< m, plane positions x_k
  int classes = 20;            ///< size classes 1 … classes−1 and ≥ classes
  bool periodic = false;       ///< periodic x axis of length `length`
  double lo = 0, length = 0;   ///< m, x range [lo, lo + length)
};

/// Cumulative counts, index plane·classes + (min(size, classes) − 1).
struct CrossingCounts {
  std::vector<std::int64_t> count;      ///< net crossings C_{k,s} (forward − backward)
  std::vector<std::int64_t> particles;  ///< net particles carried (Σ ± size)
  std::vector<std::int64_t> backward;   ///< backward crossings
  std::vector<std::int64_t> ambiguous;  ///< merge/split events at the plane (not counted above)
  std::int64_t skipped_new = 0;         ///< aggregate-steps skipped: a member was new
};

/// One counted crossing of the last update (forward or backward), for a reader that counts
/// over its own window of time or of the section (crossing_events.csv).
struct CrossingEvent {
  std::int32_t comp;   ///< the component (index into the update's aggregates)
  std::int32_t plane;  ///< plane index k
  std::int32_t size;   ///< members
  std::int32_t dir;    ///< +1 forward (X_prev < x_k ≤ X_now), −1 backward
};

/// What the counter keeps of the previous analysis step (everything it needs to continue).
struct CrossingPrevious {
  bool valid = false;
  std::vector<std::int64_t> id;    ///< ascending
  std::vector<double> x;           ///< m, per vertex
  std::vector<std::int32_t> comp;  ///< per vertex
  std::vector<double> com;         ///< m, per component (periodic: wrapped into [lo, lo + L))
  std::vector<std::int32_t> size;  ///< per component
};

class CrossingCounter {
 public:
  void configure(const CrossingConfig& c) {
    cfg_ = c;
    const std::size_t nk = c.planes.size() * static_cast<std::size_t>(c.classes);
    for (auto* v : {&counts_.count, &counts_.particles, &counts_.backward, &counts_.ambiguous})
      v->assign(nk, 0);
    counts_.skipped_new = 0;
    prev_ = CrossingPrevious{};
  }
  const CrossingConfig& config() const { return cfg_; }
  int size_class(std::int32_t size) const {
    return (size < cfg_.classes ? size : cfg_.classes) - 1;
  }

  /// One analysis step: n vertices in ascending id order with positions x and masses m, and
  /// their aggregates. `count` false: only remember this step (statistics not started yet).
  /// Fills com_now (per component, periodic: wrapped) as a by-product.
  void update(std::size_t n, const std::int64_t* id, const double* x, const double* m,
              const Aggregates& agg, bool count) {
    const std::size_t nc = agg.count();
    events_.clear();
    // previous vertex of every current one (merge join of two ascending id lists)
    prev_of_.assign(n, -1);
    if (prev_.valid) {
      std::size_t j = 0;
      const std::size_t np = prev_.id.size();
      for (std::size_t i = 0; i < n; ++i) {
        while (j < np && prev_.id[j] < id[i]) ++j;
        if (j < np && prev_.id[j] == id[i]) prev_of_[i] = static_cast<std::int32_t>(j);
      }
    }
    com_.resize(nc);
    if (stamp_.size() < prev_.size.size()) stamp_.resize(prev_.size.size(), -1);
    for (std::size_t c = 0; c < nc; ++c) {
      const std::int32_t* mem = agg.member.data() + agg.first[c];
      const std::int32_t sz = agg.size(c);
      const double xr = x[mem[0]];
      double M = 0, s = 0, d = 0;
      bool all_old = true;
      for (std::int32_t q = 0; q < sz; ++q) {
        const auto v = static_cast<std::size_t>(mem[q]);
        M += m[v];
        s += m[v] * image(x[v] - xr);
        const std::int32_t p = prev_of_[v];
        if (p < 0)
          all_old = false;
        else
          d += m[v] * image(x[v] - prev_.x[static_cast<std::size_t>(p)]);
      }
      const double X_now = xr + s / M;
      com_[c] = wrap(X_now);
      if (!count || !prev_.valid || agg.wall[c]) continue;
      if (!all_old) {
        ++counts_.skipped_new;
        continue;
      }
      const double X_prev = X_now - d / M;
      // membership change: members from several previous components, or from a larger one
      const std::int32_t B0 = prev_.comp[static_cast<std::size_t>(prev_of_[mem[0]])];
      bool changed = prev_.size[static_cast<std::size_t>(B0)] != sz;
      for (std::int32_t q = 1; q < sz && !changed; ++q)
        changed = prev_.comp[static_cast<std::size_t>(prev_of_[mem[q]])] != B0;
      for (std::size_t k = 0; k < cfg_.planes.size(); ++k) {
        const double P = plane_near(cfg_.planes[k], X_prev);
        const std::size_t at =
            k * static_cast<std::size_t>(cfg_.classes) + static_cast<std::size_t>(size_class(sz));
        if (changed && straddles(mem, sz, P, X_prev, static_cast<std::int32_t>(c))) {
          ++counts_.ambiguous[at];
          continue;
        }
        if (X_prev < P && P <= X_now) {
          ++counts_.count[at];
          counts_.particles[at] += sz;
          events_.push_back({static_cast<std::int32_t>(c), static_cast<std::int32_t>(k), sz, 1});
        } else if (X_now < P && P <= X_prev) {
          --counts_.count[at];
          counts_.particles[at] -= sz;
          ++counts_.backward[at];
          events_.push_back({static_cast<std::int32_t>(c), static_cast<std::int32_t>(k), sz, -1});
        }
      }
    }
    // this step becomes the previous one
    prev_.valid = true;
    prev_.id.assign(id, id + n);
    prev_.x.assign(x, x + n);
    prev_.comp = agg.comp;
    prev_.com = com_;
    prev_.size.resize(nc);
    for (std::size_t c = 0; c < nc; ++c) prev_.size[c] = agg.size(c);
  }

  const CrossingCounts& counts() const { return counts_; }
  CrossingCounts& counts() { return counts_; }
  const CrossingPrevious& previous() const { return prev_; }
  CrossingPrevious& previous() { return prev_; }
  /// Centres of mass of the last update's components (periodic: wrapped), m.
  const std::vector<double>& com() const { return com_; }
  /// The crossings the last update counted (in the order of its components, then planes).
  const std::vector<CrossingEvent>& events() const { return events_; }

 private:
  /// Minimum image of a displacement along a periodic x (|dx| < 3L/2: positions are wrapped
  /// at every neighbour rebuild, and a particle moves far less than L between two steps).
  double image(double dx) const {
    if (!cfg_.periodic) return dx;
    const double L = cfg_.length;
    return dx > 0.5 * L ? dx - L : dx < -0.5 * L ? dx + L : dx;
  }
  /// X into [lo, lo + L) (X is within a length of that range: a centre of mass is taken near
  /// a member, and members are wrapped at every neighbour rebuild).
  double wrap(double X) const {
    if (!cfg_.periodic) return X;
    const double lo = cfg_.lo, L = cfg_.length;
    while (X < lo) X += L;
    while (X >= lo + L) X -= L;
    return X;
  }
  /// The image of plane x_k nearest to X (periodic); x_k itself otherwise.
  double plane_near(double xk, double X) const {
    if (!cfg_.periodic) return xk;
    const double L = cfg_.length;
    while (X - xk > 0.5 * L) xk += L;
    while (X - xk < -0.5 * L) xk -= L;
    return xk;
  }
  /// Do X_prev and the previous centres of mass of the components the members came from lie
  /// on both sides of P?
  bool straddles(const std::int32_t* mem, std::int32_t sz, double P, double X_prev,
                 std::int32_t tag) {
    const bool side = X_prev >= P;
    for (std::int32_t q = 0; q < sz; ++q) {
      const auto B =
          static_cast<std::size_t>(prev_.comp[static_cast<std::size_t>(prev_of_[mem[q]])]);
      if (stamp_[B] == tag) continue;  // this component was looked at already (for this plane)
      stamp_[B] = tag;
      const double XB = X_prev + image(prev_.com[B] - X_prev);
      if ((XB >= P) != side) {
        reset_stamps(mem, q + 1);
        return true;
      }
    }
    reset_stamps(mem, sz);
    return false;
  }
  void reset_stamps(const std::int32_t* mem, std::int32_t upto) {
    for (std::int32_t q = 0; q < upto; ++q)
      stamp_[static_cast<std::size_t>(prev_.comp[static_cast<std::size_t>(prev_of_[mem[q]])])] = -1;
  }

  CrossingConfig cfg_;
  CrossingCounts counts_;
  CrossingPrevious prev_;
  std::vector<std::int32_t> prev_of_, stamp_;
  std::vector<double> com_;
  std::vector<CrossingEvent> events_;
};

}  // namespace lbdem::analysis
