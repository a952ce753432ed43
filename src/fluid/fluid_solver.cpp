// FluidSolver implementation: storage, link lists, the fused sweep and the boundary passes.
// See include/lbdem/fluid/fluid_solver.hpp for the scheme.
#include "lbdem/fluid/fluid_solver.hpp"

#include <omp.h>
#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "lbdem/fluid/boundary.hpp"
#include "lbdem/fluid/collision.hpp"
#include "lbdem/lattice/d2q9.hpp"
#include "lbdem/lattice/d3q19.hpp"
#ifdef __AVX__
#include <immintrin.h>
#endif

namespace lbdem::fluid {
namespace {

/// 2 MiB-aligned buffer (transparent huge pages: 38 streams need few TLB entries).
template <class T>
class AlignedBuffer {
 public:
  explicit AlignedBuffer(std::size_t n) : n_(n) {
    constexpr std::size_t kAlign = std::size_t(2) << 20;
    const std::size_t bytes = ((n * sizeof(T) + kAlign - 1) / kAlign) * kAlign;
    p_ = static_cast<T*>(std::aligned_alloc(kAlign, bytes));
    if (!p_) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(p_, bytes, MADV_HUGEPAGE);
#endif
  }
  ~AlignedBuffer() {
    std::free(p_);
  }
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  T* data() const {
    return p_;
  }
  std::size_t size() const {
    return n_;
  }

 private:
  T* p_ = nullptr;
  std::size_t n_ = 0;
};

inline Index round_up(Index v, Index m) {
  return (v + m - 1) / m * m;
}

/// The two storages of the AA pattern's one lattice (see SolverImpl::slot).
enum class Storage { kSwapped = 0, kPushed = 1 };

template <class L, class T>
class SolverImpl final : public Solver {
  static constexpr int Q = L::Q;
  static constexpr int D = L::D;
  /// Interior x offset inside a row (ghost at XO−1): keeps x = 0 on a 64-byte (cache line,
  /// AVX-512 vector) boundary so every W-cell group is stored with one aligned streaming store.
  static constexpr int XO = static_cast<int>(64 / sizeof(T));
  static constexpr int kChunk = 64;  ///< cells per row chunk (row buffer stays in L1)

 public:
  explicit SolverImpl(SolverSetup s) : s_(std::move(s)) {
    nx_ = s_.n[0];
    ny_ = s_.n[1];
    nz_ = D == 3 ? s_.n[2] : 1;
    if (nx_ < 1 || ny_ < 1 || nz_ < 1) throw std::invalid_argument("solver: empty box");
    if (s_.open_x && nx_ < 4) throw std::invalid_argument("solver: open ends need nx >= 4");
    sx_ = round_up(nx_ + XO + 1, XO);
    ny_p_ = ny_ + 2;
    nz_p_ = D == 3 ? nz_ + 2 : 1;
    sy_ = sx_ * ny_p_;
    const Index ntot = sy_ * nz_p_;
    // population stride: aligned, and staggered by 576 B so the Q arrays do not share
    // cache sets / 4 KiB alias slots
    stride_ = round_up(ntot, XO) + 9 * XO;
    for (int i = 0; i < Q; ++i)
      off_[i] = L::c[i][0] + sx_ * L::c[i][1] + (D == 3 ? sy_ * L::c[i][2] : 0);
    buf_ = std::make_unique<AlignedBuffer<T>>(std::size_t(Q) * std::size_t(stride_));
    f_ = buf_->data();
    // first touch with the sweep's row partition
#pragma omp parallel for schedule(static)
    for (Index r = 0; r < Index(Q); ++r) std::memset(f_ + r * stride_, 0, stride_ * sizeof(T));
    porous_ = !s_.eps.empty();
    // tiny boxes (tests): thread start-up would cost more than the sweep; results do not
    // depend on the thread count either way
    parallel_ = Index(nx_) * ny_ * nz_ >= 32768;
    build_flags();
    build_links();
    select_sweep();
  }

  const SolverSetup& setup() const override {
    return s_;
  }
  bool fluid(int i, int j, int k) const override {
    return fluid_[box(i, j, k)] != 0;
  }
  Index fluid_nodes() const override {
    return n_fluid_;
  }
  double memory_bytes() const override {
    return double(buf_->size()) * sizeof(T) + double(fluid_.size()) +
           (porous_ ? 3.0 * 8 * double(fluid_.size()) : 0.0) +
           double(links_[0].size() + links_[1].size()) * sizeof(Link) +
           double(copies_[0].size() + copies_[1].size()) * sizeof(Copy);
  }

  void initialize(const std::function<void(int, int, int, double&, double*)>& init) override {
    const Index nbox = Index(nx_) * ny_ * nz_;
#pragma omp parallel for schedule(static)
    for (Index bi = 0; bi < nbox; ++bi) {
      const int i = int(bi % nx_), j = int((bi / nx_) % ny_), k = int(bi / (Index(nx_) * ny_));
      double rho = 1, u[3] = {0, 0, 0};
      if (fluid_[bi]) init(i, j, k, rho, u);
      double feq[Q];
      const double inv_eps = porous_       ? 1.0 / s_.eps[bi]
                             : s_.exchange ? 1.0 / s_.exchange->eps[bi]
                                           : 1.0;
      equilibrium<L>(rho, u, inv_eps, feq);
      const Index n = node(i, j, k);
      for (int q = 0; q < Q; ++q) f_[slot(cur_, q, n)] = T(feq[q] - L::w[q]);
    }
    fill_slots(cur_);
  }

  void step() override {
    const Storage next = cur_ == Storage::kSwapped ? Storage::kPushed : Storage::kSwapped;
    (this->*sweep_[int(next)])();
    open_boundaries(next);
    cur_ = next;
    fill_slots(cur_);
  }

  void macroscopic(std::vector<double>& rho, std::vector<double>& u) const override {
    switch (feature_) {
      case Feature::kPlain:
        macro_impl<Feature::kPlain>(rho, u);
        break;
      case Feature::kForce:
        macro_impl<Feature::kForce>(rho, u);
        break;
      case Feature::kPorous:
        macro_impl<Feature::kPorous>(rho, u);
        break;
      case Feature::kCoupled:
        macro_impl<Feature::kCoupled>(rho, u);
        break;
    }
  }

  double mass() const override {
    const Index rows = Index(ny_) * nz_;
    std::vector<double> part(rows, 0.0);
#pragma omp parallel for schedule(static)
    for (Index r = 0; r < rows; ++r) {
      const int j = int(r % ny_), k = int(r / ny_);
      double s = 0;
      for (int x = 0; x < nx_; ++x) {
        if (!fluid_[r * nx_ + x]) continue;
        const Index n = node(x, j, k);
        double m = 0.0;  // δρ = Σ f̃_i
        for (int q = 0; q < Q; ++q) m += double(f_[slot(cur_, q, n)]);
        s += m;
      }
      part[r] = s;
    }
    double total = 0;
    for (double v : part) total += v;
    return double(n_fluid_) + total;
  }

  std::array<double, 3> momentum() const override {
    const Index rows = Index(ny_) * nz_;
    std::vector<std::array<double, 3>> part(rows, {0, 0, 0});
#pragma omp parallel for schedule(static)
    for (Index r = 0; r < rows; ++r) {
      const int j = int(r % ny_), k = int(r / ny_);
      std::array<double, 3> s{0, 0, 0};
      for (int x = 0; x < nx_; ++x) {
        if (!fluid_[r * nx_ + x]) continue;
        const Index n = node(x, j, k);
        for (int q = 1; q < Q; ++q) {  // f̃ = f − w: Σ w c = 0, so f̃ carries all of Σ f c
          const double f = double(f_[slot(cur_, q, n)]);
          for (int a = 0; a < D; ++a) s[a] += f * L::c[q][a];
        }
      }
      part[r] = s;
    }
    std::array<double, 3> total{0, 0, 0};
    for (const auto& v : part)
      for (int a = 0; a < 3; ++a) total[a] += v[a];
    return total;
  }

  Health health(double rho_bound, double u_bound) const override {
    const Index rows = Index(ny_) * nz_;
    std::vector<Health> first(rows);
#pragma omp parallel for schedule(static)
    for (Index r = 0; r < rows; ++r) {
      const int j = int(r % ny_), k = int(r / ny_);
      for (int x = 0; x < nx_; ++x) {
        if (!fluid_[r * nx_ + x]) continue;
        const Index n = node(x, j, k);
        double f[Q], rho, jx, jy, jz;
        for (int q = 0; q < Q; ++q) f[q] = double(f_[slot(cur_, q, n)]) + L::w[q];
        moments<L>(f, rho, jx, jy, jz);
        const double u = std::sqrt(jx * jx + jy * jy + jz * jz) / rho;
        if (!std::isfinite(rho) || !std::isfinite(u) || std::abs(rho - 1) > rho_bound ||
            u > u_bound) {
          first[r] = Health{false, x, j, k, rho, u};
          break;
        }
      }
    }
    for (const Health& h : first)
      if (!h.ok) return h;
    return Health{};
  }

  void save_populations(std::vector<double>& f) const override {
    const Index nbox = Index(nx_) * ny_ * nz_;
    f.resize(std::size_t(Q) * std::size_t(nbox));
#pragma omp parallel for schedule(static) if (parallel_)
    for (Index bi = 0; bi < nbox; ++bi) {
      const int i = int(bi % nx_), j = int((bi / nx_) % ny_), k = int(bi / (Index(nx_) * ny_));
      const Index n = node(i, j, k);
      for (int q = 0; q < Q; ++q) f[std::size_t(q * nbox + bi)] = double(f_[slot(cur_, q, n)]);
    }
  }

  void load_populations(const std::vector<double>& f) override {
    const Index nbox = Index(nx_) * ny_ * nz_;
    if (f.size() != std::size_t(Q) * std::size_t(nbox))
      throw std::invalid_argument("populations: " + std::to_string(f.size()) + " values, the " +
                                  "lattice needs " + std::to_string(Q * nbox));
#pragma omp parallel for schedule(static) if (parallel_)
    for (Index bi = 0; bi < nbox; ++bi) {
      const int i = int(bi % nx_), j = int((bi / nx_) % ny_), k = int(bi / (Index(nx_) * ny_));
      const Index n = node(i, j, k);
      for (int q = 0; q < Q; ++q) f_[slot(cur_, q, n)] = T(f[std::size_t(q * nbox + bi)]);
    }
    fill_slots(cur_);
  }

  std::uint64_t fingerprint() const override {
    std::uint64_t h = 1469598103934665603ull;
    for (int k = 0; k < nz_; ++k)
      for (int j = 0; j < ny_; ++j)
        for (int i = 0; i < nx_; ++i) {
          if (!fluid_[box(i, j, k)]) continue;
          for (int q = 0; q < Q; ++q) {
            const T v = f_[slot(cur_, q, node(i, j, k))];
            unsigned char bytes[sizeof(T)];
            std::memcpy(bytes, &v, sizeof(T));
            for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
          }
        }
    return h;
  }

 private:
  /// A run of `len` slots filled as A[dst + l] = ca·A[a + l] + cb·A[b + l] (a link list
  /// merged where consecutive links have consecutive addresses and equal coefficients: a
  /// straight wall's links along a row, a pipe's along its axis).
  struct Link {
    Index dst, a, b;
    double ca, cb;
    Index len;
  };
  /// A run of periodic copies A[dst + l] = A[src + l] (a face's row, or one slot).
  struct Copy {
    Index dst, src, len;
  };
  /// Population q of node n (its post-collision value f*_q(n)) before it has an address.
  struct Ref {
    int q;
    Index n;
  };
  struct RefLink {
    Ref dst, a, b;
    double ca, cb;
  };
  struct OpenNode {
    Index node, inner;
    std::array<double, 3> u;
  };

  /// Where f*_r(x), the post-collision population r of node x, lies in storage s (AA pattern,
  /// Bailey et al. 2009): kSwapped (after the in-place step) in slot opp(r) of x itself,
  /// kPushed (after the pushing step) in slot r of x + c_r, where node x + c_r pulls it from.
  Index slot(Storage s, int r, Index x) const {
    return s == Storage::kSwapped ? Index(L::opp[r]) * stride_ + x
                                  : Index(r) * stride_ + x + off_[r];
  }

  Index node(int i, int j, int k) const {
    return Index(i + XO) + sx_ * Index(j + 1) + (D == 3 ? sy_ * Index(k + 1) : 0);
  }
  Index box(int i, int j, int k) const {
    return Index(i) + Index(nx_) * (j + Index(ny_) * k);
  }

  void build_flags() {
    const Index nbox = Index(nx_) * ny_ * nz_;
    fluid_.assign(nbox, 1);
    if (!s_.solid.empty()) {
      if (Index(s_.solid.size()) != nbox) throw std::invalid_argument("solver: solid size");
      for (Index b = 0; b < nbox; ++b) fluid_[b] = s_.solid[b] ? 0 : 1;
    }
    n_fluid_ = 0;
    for (auto f : fluid_) n_fluid_ += f;
    // rows (along x) with at least one fluid node: the sweep skips all-solid rows (the pipe's
    // corners), which is free of per-cell branches because a pipe row is all fluid or all solid
    rows_.clear();
    for (Index r = 0; r < Index(ny_) * nz_; ++r) {
      bool any = false;
      for (int x = 0; x < nx_; ++x) any = any || fluid_[r * nx_ + x];
      if (any) rows_.push_back(int(r));
    }
    if (porous_ && (Index(s_.eps.size()) != nbox || Index(s_.lin.size()) != nbox ||
                    Index(s_.quad.size()) != nbox))
      throw std::invalid_argument("solver: porous field size");
  }

  /// Where a pulled population comes from: a fluid node (maybe through a periodic image),
  /// a wall/solid node, or an open end.
  enum class Source { kFluid, kImage, kWall, kOpen };

  Source classify(int si, int sj, int sk, int& wi, int& wj, int& wk) const {
    int w[3] = {si, sj, sk};
    const int n[3] = {nx_, ny_, nz_};
    bool image = false;
    for (int a = 0; a < D; ++a) {
      if (w[a] >= 0 && w[a] < n[a]) continue;
      if (s_.periodic[a]) {
        w[a] = (w[a] + n[a]) % n[a];
        image = true;
      } else {
        if (a == 0 && s_.open_x) return Source::kOpen;
        return Source::kWall;
      }
    }
    wi = w[0];
    wj = w[1];
    wk = w[2];
    if (!fluid_[box(wi, wj, wk)]) return Source::kWall;
    return image ? Source::kImage : Source::kFluid;
  }

  void build_links() {
    const bool any_solid = !s_.solid.empty();
    std::vector<std::array<Ref, 2>> image_;  // (slot pulled, its periodic image)
    std::vector<RefLink> wall_;
    for (int k = 0; k < nz_; ++k)
      for (int j = 0; j < ny_; ++j)
        for (int i = 0; i < nx_; ++i) {
          if (!fluid_[box(i, j, k)]) continue;
          const bool face = i == 0 || i == nx_ - 1 || j == 0 || j == ny_ - 1 ||
                            (D == 3 && (k == 0 || k == nz_ - 1));
          if (!face && !any_solid) continue;
          const Index x = node(i, j, k);
          for (int q = 1; q < Q; ++q) {
            int wi = 0, wj = 0, wk = 0;
            const int si = i - L::c[q][0], sj = j - L::c[q][1], sk = k - L::c[q][2];
            const Source src = classify(si, sj, sk, wi, wj, wk);
            // the slot node x pulls f_q from: f*_q at the upstream (ghost or solid) node
            const Ref dst{q, x - off_[q]};
            if (src == Source::kImage) {
              image_.push_back({dst, Ref{q, node(wi, wj, wk)}});
            } else if (src == Source::kWall) {
              // link from x along p = opp(q) into the wall: f_q(x, t+1) from Bouzidi/BB
              const int p = L::opp[q];
              double qw = s_.wall_q ? s_.wall_q(i, j, k, p) : 0.5;
              RefLink l{dst, Ref{p, x}, Ref{p, x}, 1.0, 0.0};
              const BouzidiCoefficients bz = bouzidi(qw);
              if (qw != 0.5 && bz.uses_upstream) {
                // needs f_p*(x − c_p) = f_p*(x + c_q): a fluid node
                int bi = 0, bj = 0, bk = 0;
                const Source s2 =
                    classify(i + L::c[q][0], j + L::c[q][1], k + L::c[q][2], bi, bj, bk);
                if (s2 == Source::kFluid || s2 == Source::kImage) {
                  l.ca = bz.ca;
                  l.b = Ref{p, node(bi, bj, bk)};
                  l.cb = bz.cb;
                }  // else: halfway bounce-back fallback (thin gap)
              } else if (qw != 0.5) {
                l.ca = bz.ca;
                l.b = Ref{q, x};
                l.cb = bz.cb;
              }
              wall_.push_back(l);
            }
          }
        }
    if (s_.open_x) {
      for (int k = 0; k < nz_; ++k)
        for (int j = 0; j < ny_; ++j) {
          if (fluid_[box(0, j, k)]) {
            const auto u = s_.inlet_u.empty() ? std::array<double, 3>{0, 0, 0}
                                              : s_.inlet_u[std::size_t(j + ny_ * k)];
            inlet_.push_back({node(0, j, k), node(1, j, k), u});
          }
          if (fluid_[box(nx_ - 1, j, k)])
            outlet_.push_back({node(nx_ - 1, j, k), node(nx_ - 2, j, k), {0, 0, 0}});
        }
    }
    // the same lists in each storage's addresses
    for (int s = 0; s < 2; ++s) {
      const auto st = Storage(s);
      const auto at = [&](const Ref& r) { return slot(st, r.q, r.n); };
      std::vector<Copy> c;
      for (const auto& [d, src] : image_) c.push_back({at(d), at(src), 1});
      std::vector<Link> w;
      for (const RefLink& l : wall_) w.push_back({at(l.dst), at(l.a), at(l.b), l.ca, l.cb, 1});
      // Every destination is filled once and is no other fill's source (each slot has one
      // upstream node), so the order is free: sorted by address and merged into runs.
      const auto by_dst = [](const auto& x, const auto& y) { return x.dst < y.dst; };
      std::sort(c.begin(), c.end(), by_dst);
      std::sort(w.begin(), w.end(), by_dst);
      for (const Copy& x : c) {
        Copy* r = copies_[s].empty() ? nullptr : &copies_[s].back();
        if (r && x.dst == r->dst + r->len && x.src == r->src + r->len)
          ++r->len;
        else
          copies_[s].push_back(x);
      }
      for (const Link& x : w) {
        Link* r = links_[s].empty() ? nullptr : &links_[s].back();
        if (r && x.dst == r->dst + r->len && x.a == r->a + r->len && x.b == r->b + r->len &&
            x.ca == r->ca && x.cb == r->cb)
          ++r->len;
        else
          links_[s].push_back(x);
      }
    }
  }

  /// Fill the ghost/solid slots that fluid nodes pull (physics.md §2.5), in storage s.
  void fill_slots(Storage s) const {
    T* A = f_;
    const int si = int(s);
    const Index np = Index(copies_[si].size()), nl = Index(links_[si].size());
    const Copy* cp = copies_[si].data();
    const Link* lk = links_[si].data();
#pragma omp parallel if (parallel_)
    {
#pragma omp for schedule(static) nowait
      for (Index p = 0; p < np; ++p) {
        const Copy& c = cp[p];
        for (Index l = 0; l < c.len; ++l) A[c.dst + l] = A[c.src + l];
      }
#pragma omp for schedule(static)
      for (Index r = 0; r < nl; ++r) {
        const Link& k = lk[r];
        // f̃ = f − w is linear with ca + cb = 1 and equal weights, so it mixes like f
        for (Index l = 0; l < k.len; ++l)
          A[k.dst + l] = T(k.ca * double(A[k.a + l]) + k.cb * double(A[k.b + l]));
      }
    }
  }

  /// Non-equilibrium extrapolation [GZS02b] on the open ends, post-collision form:
  /// f*(x_b) = f^eq(ρ_b, u_b) + [f* − f^eq](x_b + n).
  void open_boundaries(Storage s) const {
    if (!s_.open_x) return;
    T* B = f_;
    const Index ni = Index(inlet_.size()), no = Index(outlet_.size());
#pragma omp parallel for schedule(static) if (parallel_)
    for (Index t = 0; t < ni + no; ++t) {
      const bool in = t < ni;
      const OpenNode& o = in ? inlet_[t] : outlet_[t - ni];
      double f1[Q], fb[Q];
      for (int q = 0; q < Q; ++q) f1[q] = double(B[slot(s, q, o.inner)]) + L::w[q];
      neq_extrapolation<L>(f1, s_.G.data(), in, o.u.data(), s_.rho_out, fb);
      for (int q = 0; q < Q; ++q) B[slot(s, q, o.node)] = T(fb[q] - L::w[q]);
    }
  }

  /// Per-node coefficient rows of the porous and coupled sweeps (offset to the chunk start).
  struct Aux {
    const double *eps = nullptr, *lin = nullptr, *quad = nullptr;
    const double *fx = nullptr, *fy = nullptr, *fz = nullptr;
    double* usum[3] = {nullptr, nullptr, nullptr};  ///< ExchangeFields::usum, when kept
    Aux at(Index o) const {
      auto sh = [o](auto* q) { return q ? q + o : nullptr; };
      return {sh(eps),
              sh(lin),
              sh(quad),
              sh(fx),
              sh(fy),
              sh(fz),
              {sh(usum[0]), sh(usum[1]), sh(usum[2])}};
    }
  };

  /// The coupled sweep adds the velocity each collision used to ExchangeFields::usum when the
  /// coupling keeps it (a branch per group, taken the same way for a whole sweep).
  template <Feature kF, class V>
  static inline __attribute__((always_inline)) auto velocity_sink(const Aux& x, int o) {
    return [&x, o ](const V* u) __attribute__((always_inline)) {
      if constexpr (kF == Feature::kCoupled) {
        if (x.usum[0]) {
          for (int a = 0; a < D; ++a)
            simd::store(x.usum[a] + o, simd::load<V>(x.usum[a] + o) + u[a]);
        }
      } else {
        (void)u;
      }
    };
  }

  template <Feature kF, class V>
  static inline __attribute__((always_inline)) PorousCell<V> load_cell(const Aux& x, int o) {
    PorousCell<V> p;
    if constexpr (kF == Feature::kPorous) {
      p.eps = simd::load<V>(x.eps + o);
      p.lin = simd::load<V>(x.lin + o);
      p.quad = simd::load<V>(x.quad + o);
    } else if constexpr (kF == Feature::kCoupled) {
      p.eps = simd::load<V>(x.eps + o);
      p.lin = simd::load<V>(x.lin + o);
      p.fx = simd::load<V>(x.fx + o);
      p.fy = simd::load<V>(x.fy + o);
      if constexpr (D == 3) p.fz = simd::load<V>(x.fz + o);
    }
    return p;
  }

  /// One SIMD group (V = simd::VecD, W cells) or one cell (V = double) at offset x of a chunk.
  /// s[q] points at the slots f_q is pulled from; in either AA storage f*_q goes to the slot
  /// f_q̄ came from (s[q̄]), so one pointer per population serves both. kShift (the pushing step
  /// in double with AVX-512): the populations with c_x ≠ 0 lie one cell off the 64-byte grid
  /// (pulled at x − c_x, pushed to x + c_x), and are read and written as aligned vectors with a
  /// lane shift (simd::load_off, store_off): the same values, no access split across two lines.
  template <class Coll, Feature kF, bool kNT, bool kShift, class V>
  static inline __attribute__((always_inline)) void cell_group(T* const* s, int x, const Coll& coll,
                                                               const double* g, const Aux& aux) {
    constexpr bool kVecShift = kShift && !std::is_same_v<V, double>;
    if constexpr (std::is_same_v<Coll, Trt>) {
      const PorousCell<V> p = load_cell<kF, V>(aux, x);
      auto ld = [&](auto qc) __attribute__((always_inline)) {
        constexpr int q = decltype(qc)::value;
        constexpr int cx = L::c[q][0];
        if constexpr (kVecShift && cx != 0)
          return simd::load_off<-cx>(s[q] + x);
        else
          return simd::load<V>(s[q] + x);
      };
      auto st = [&](auto qc, V v) __attribute__((always_inline)) {
        constexpr int q = decltype(qc)::value;
        constexpr int cx = L::c[q][0];
        if constexpr (kVecShift && cx != 0)
          simd::store_off<cx>(s[L::opp[q]] + x, v);
        else if constexpr (kNT && !std::is_same_v<V, double>)
          simd::stream(s[L::opp[q]] + x, v);
        else
          simd::store(s[L::opp[q]] + x, v);
      };
      collide_trt_pairs<L, kF, V>(ld, st, coll, g, p, velocity_sink<kF, V>(aux, x));
      return;
    }
    V f[Q], fo[Q];
    static_for<Q>([&](auto ic) {
      constexpr int q = decltype(ic)::value;
      f[q] = simd::load<V>(s[q] + x);
    });
    const PorousCell<V> p = load_cell<kF, V>(aux, x);
    collide<L, Coll, kF>(f, fo, coll, g, p, velocity_sink<kF, V>(aux, x));
    static_for<Q>([&](auto ic) {
      constexpr int q = decltype(ic)::value;
      if constexpr (kNT && !std::is_same_v<V, double>)
        simd::stream(s[L::opp[q]] + x, fo[q]);
      else
        simd::store(s[L::opp[q]] + x, fo[q]);
    });
  }

  /// The branch-free inner loop over one row chunk: W cells at a time with explicit SIMD
  /// (GCC vector extensions), then a scalar tail.
  template <class Coll, Feature kF, bool kNT, bool kShift>
  __attribute__((flatten)) static void chunk_kernel(T* const* pull, int n, const Coll coll,
                                                    const double* G, const Aux aux) {
    constexpr int W = simd::kWidth;
    // local copy: the streaming stores could alias G[] (and the pointer arrays), which would
    // force the compiler to reload and re-derive the force terms in every iteration
    const double g[3] = {G[0], G[1], G[2]};
    T* s[Q];
    for (int q = 0; q < Q; ++q) s[q] = pull[q];
    int x = 0;
    for (; x + W <= n; x += W) cell_group<Coll, kF, kNT, kShift, simd::VecD>(s, x, coll, g, aux);
    for (; x < n; ++x) cell_group<Coll, kF, kNT, kShift, double>(s, x, coll, g, aux);
  }

  /// The coefficient rows of the current feature (the coupled fields are re-read every step:
  /// the coupling rewrites them between steps).
  Aux aux_fields() const {
    Aux a;
    if (feature_ == Feature::kPorous) {
      a.eps = s_.eps.data(), a.lin = s_.lin.data(), a.quad = s_.quad.data();
    } else if (feature_ == Feature::kCoupled) {
      const ExchangeFields& e = *s_.exchange;
      a.eps = e.eps.data(), a.lin = e.kb.data();
      a.fx = e.fx.data(), a.fy = e.fy.data(), a.fz = e.fz.data();
      if (!e.usum[0].empty())
        for (int c = 0; c < 3; ++c) a.usum[c] = s_.exchange->usum[c].data();
    }
    return a;
  }

  /// One step of the AA pattern: reads the state in storage cur_, writes storage `To` in the
  /// same lattice. Every slot a node reads is one it writes (its own, or its neighbours' that
  /// only it reads), so the update is in place and free of races between nodes; within a cell
  /// each population pair is loaded before it is stored (collide_trt_pairs, collide). No
  /// __restrict: reads and writes share the one buffer.
  template <class Coll, Feature kF, bool kNT, Storage To>
  void sweep_impl() {
    static_assert(!kNT || To == Storage::kSwapped, "streaming stores need the aligned writes");
    constexpr Storage From = To == Storage::kSwapped ? Storage::kPushed : Storage::kSwapped;
    // x = 0 of a row and every chunk start lie on the 64-byte grid (XO, kChunk), so a pushed
    // population with c_x ≠ 0 is exactly one cell off it. D3Q19 only: there 10 of 19
    // populations are shifted and the sweep is bound by memory (+8 % at 256³, 2 threads); in
    // D2Q9 6 of 9 are, the grids sit in cache, and the shifts and masked stores cost more than
    // the split accesses (−10 to −20 %, docs/performance.md)
    constexpr bool kShift = simd::kLaneShift && L::D == 3 && To == Storage::kPushed &&
                            std::is_same_v<T, double> && kChunk % simd::kWidth == 0;
    T* const F = f_;
    const Index rows = Index(rows_.size());
    const int* row_list = rows_.data();
    const double G[3] = {s_.G[0], s_.G[1], s_.G[2]};
    const Coll coll = coll_of<Coll>();
    const Aux aux = aux_fields();
#pragma omp parallel if (parallel_)
    {
#pragma omp for schedule(static)
      for (Index t = 0; t < rows; ++t) {
        const Index r = row_list[t];
        const int j = int(r % ny_), k = int(r / ny_);
        const Index base = node(0, j, k);
        for (int x0 = 0; x0 < nx_; x0 += kChunk) {
          const int n = std::min(kChunk, nx_ - x0);
          T* pull[Q];  // f_q(x) = f*_q(x − c_q); f*_q(x) goes to pull[q̄] (cell_group)
          for (int q = 0; q < Q; ++q) pull[q] = F + slot(From, q, base + x0 - off_[q]);
          chunk_kernel<Coll, kF, kNT, kShift>(pull, n, coll, G, aux.at(r * nx_ + x0));
        }
      }
#ifdef __AVX__
      if constexpr (kNT) _mm_sfence();
#endif
    }
  }

  template <Feature kF>
  void macro_impl(std::vector<double>& rho, std::vector<double>& u) const {
    const Index nbox = Index(nx_) * ny_ * nz_;
    rho.assign(nbox, 1.0);
    u.assign(3 * nbox, 0.0);
    const double G[3] = {s_.G[0], s_.G[1], s_.G[2]};
    const Aux aux = aux_fields();
    // Row by row (x fastest, as the box index), W cells at a time with the sweep's SIMD cell
    // kernel (cell_velocity on VecD), then a scalar tail: no integer division per node (perf of
    // the two-way pipe: three per node made this pass cost more than the collide-and-stream
    // sweep). Solid nodes of a row are computed with the rest and not stored (rho = 1, u = 0
    // there); each lane does the scalar arithmetic, so the values are those of one cell at a time.
    const Index rows = Index(ny_) * nz_;
#pragma omp parallel for schedule(static)
    for (Index r = 0; r < rows; ++r) {
      const int j = int(r % ny_), k = int(r / ny_);
      const Index b0 = r * nx_, n0 = node(0, j, k);
      const T* src[Q];
      for (int q = 0; q < Q; ++q) src[q] = f_ + slot(cur_, q, n0 - off_[q]);
      const Aux ax = aux.at(b0);
      const std::uint8_t* fl = fluid_.data() + b0;
      double* rr = rho.data() + b0;
      double* uu = u.data() + 3 * b0;
      const auto group = [&]<class V>(int x) __attribute__((always_inline)) {
        V f[Q], drho, rh, uv[3], acc[3];
        static_for<Q>([&](auto ic) {
          constexpr int q = decltype(ic)::value;
          f[q] = simd::load<V>(src[q] + x);
        });
        const PorousCell<V> p = load_cell<kF, V>(ax, x);
        cell_velocity<L, kF>(f, G, p, drho, rh, uv, acc);
        constexpr int lanes = std::is_same_v<V, double> ? 1 : simd::kWidth;
        for (int l = 0; l < lanes; ++l) {
          if (!fl[x + l]) continue;
          const auto lane = [l](V v) {
            if constexpr (std::is_same_v<V, double>)
              return (void)l, v;
            else
              return double(v[l]);
          };
          rr[x + l] = lane(rh);
          for (int c = 0; c < 3; ++c) uu[3 * (x + l) + c] = lane(uv[c]);
        }
      };
      int x = 0;
      for (; x + simd::kWidth <= nx_; x += simd::kWidth) group.template operator()<simd::VecD>(x);
      for (; x < nx_; ++x) group.template operator()<double>(x);
    }
    // open-end nodes: their own post-collision moments (Σ c f* = ρu + ρG/2)
    for (const auto* list : {&inlet_, &outlet_})
      for (const OpenNode& o : *list) {
        double f[Q], r, j[3];
        for (int q = 0; q < Q; ++q) f[q] = double(f_[slot(cur_, q, o.node)]) + L::w[q];
        moments<L>(f, r, j[0], j[1], j[2]);
        // node index → box index
        const Index rel = o.node - node(0, 0, 0);
        const Index kk = D == 3 ? rel / sy_ : 0;
        const Index jj = (rel - kk * sy_) / sx_;
        const Index ii = rel - kk * sy_ - jj * sx_;
        const Index bi = box(int(ii), int(jj), int(kk));
        rho[bi] = r;
        for (int a = 0; a < D; ++a) u[3 * bi + a] = j[a] / r - 0.5 * G[a];
      }
  }

  template <class Coll>
  Coll coll_of() const {
    if constexpr (std::is_same_v<Coll, Bgk>)
      return bgk_;
    else
      return trt_;
  }

  template <class Coll, Feature kF>
  void select_nt() {
    // streaming stores only in the in-place step (its writes are aligned, the pushed ones not)
    if (s_.nontemporal)
      sweep_[int(Storage::kSwapped)] = &SolverImpl::sweep_impl<Coll, kF, true, Storage::kSwapped>;
    else
      sweep_[int(Storage::kSwapped)] = &SolverImpl::sweep_impl<Coll, kF, false, Storage::kSwapped>;
    sweep_[int(Storage::kPushed)] = &SolverImpl::sweep_impl<Coll, kF, false, Storage::kPushed>;
  }
  template <class Coll>
  void select_feature() {
    switch (feature_) {
      case Feature::kPlain:
        select_nt<Coll, Feature::kPlain>();
        break;
      case Feature::kForce:
        select_nt<Coll, Feature::kForce>();
        break;
      case Feature::kPorous:
        select_nt<Coll, Feature::kPorous>();
        break;
      case Feature::kCoupled:
        select_nt<Coll, Feature::kCoupled>();
        break;
    }
  }
  void select_sweep() {
    feature_ = s_.exchange ? Feature::kCoupled
               : porous_   ? Feature::kPorous
               : s_.force  ? Feature::kForce
                           : Feature::kPlain;
    bgk_ = Bgk{1.0 / s_.tau};
    trt_ = Trt::from_tau_magic(s_.tau, s_.magic);
    if (s_.bgk)
      select_feature<Bgk>();
    else
      select_feature<Trt>();
  }

  SolverSetup s_;
  int nx_ = 1, ny_ = 1, nz_ = 1;
  Index sx_ = 0, sy_ = 0, ny_p_ = 0, nz_p_ = 0, stride_ = 0;
  std::array<Index, Q> off_{};
  std::unique_ptr<AlignedBuffer<T>> buf_;
  T* f_ =
      nullptr;  ///< the one lattice: post-collision populations in storage cur_, pull slots filled
  Storage cur_ = Storage::kSwapped;
  bool porous_ = false;
  bool parallel_ = true;
  Feature feature_ = Feature::kPlain;
  Bgk bgk_;
  Trt trt_;
  std::vector<std::uint8_t> fluid_;
  std::vector<int> rows_;  ///< rows (j + ny·k) the sweep updates
  Index n_fluid_ = 0;
  std::vector<Copy> copies_[2];  ///< periodic copies, per storage
  std::vector<Link> links_[2];   ///< bounce-back / Bouzidi links, per storage
  std::vector<OpenNode> inlet_, outlet_;
  using SweepFn = void (SolverImpl::*)();
  SweepFn sweep_[2] = {nullptr, nullptr};  ///< the step that writes storage 0 / 1
};

}  // namespace

template <class L, class T>
std::unique_ptr<Solver> make_solver(SolverSetup setup) {
  return std::make_unique<SolverImpl<L, T>>(std::move(setup));
}

template std::unique_ptr<Solver> make_solver<lattice::D2Q9, double>(SolverSetup);
template std::unique_ptr<Solver> make_solver<lattice::D3Q19, double>(SolverSetup);
template std::unique_ptr<Solver> make_solver<lattice::D2Q9, float>(SolverSetup);
template std::unique_ptr<Solver> make_solver<lattice::D3Q19, float>(SolverSetup);

}  // namespace lbdem::fluid
