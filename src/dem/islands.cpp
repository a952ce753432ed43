// Implicit aggregates (docs/dem.md, "Implicit aggregates"; issue 16): inside a multi-rate window,
// the particles held together by adhered JKR contacts (normal forces only: no sliding, rolling
// or twisting springs) and out of reach of anything else take one linearly implicit (backward
// Euler) step of the window's length instead of the contact sub-steps.
//
// An island is a connected component of active contacts among such particles; frozen partners
// are anchors. Per island, with x' = x + h v' and the contact forces linearised at the window
// start (elastic JKR stiffness k = dF/dδ along n, the geometric stiffness F/dist across it, the
// Tsuji dashpot η along n) and the drag K (u − v') of the window:
//   (M/h + C + h K_st + K_d) v' = M v/h + F_e + G + F_ext + K_d u,
// solved with Eigen (dense LDLT for a few particles, sparse LDLT above). Backward Euler is
// L-stable: the contact oscillation (period ≈ the fluid step at the paper's E*), damped in a few
// periods by the dashpot anyway, is damped at once, and the slow motion of the aggregate (its
// drift and tumbling with the flow, time scales 10³–10⁴ fluid steps) is integrated to O(h).
// Onset and break stay at the contact step: an island is formed only when every contact's overlap
// stays above −0.347 δ_c (s³ = 0.55, the stable branch with k > 0, well before the pull-off at
// −0.48 δ_c and the break at −δ_c) for any motion within the members' displacement bounds, when
// no member has a wall contact, a fresh onset (its dipole pending) or a driven partner, and when
// every other listed pair's gap exceeds the member's bound plus the partner's reach (the free
// particles' test). After the solve every contact is checked again: one below the band, or a pair
// apart that now overlaps (a contact onset the window did not resolve) is counted
// (MultirateStats::island_rejects, in run.json), never silent; so is a member that moved beyond
// its bound without such an overlap (island_excess: the bound is an estimate for a member
// whose partners pull it).
#define EIGEN_DONT_PARALLELIZE                          // one solve per island, islands in parallel
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // GCC 12 on Eigen's AVX-512 paths
#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "lbdem/analysis/kernels/union_find.hpp"
#include "lbdem/dem/dem_solver.hpp"
#include "team.hpp"

namespace lbdem::dem {

namespace {
using detail::Clock;
using detail::seconds;
using SparseLdlt = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower>;

/// The sparse LDLT's symbolic analysis (AMD ordering, elimination tree) of the islands' matrix
/// patterns, kept per thread: an aggregate keeps its contacts for thousands of windows, so its
/// pattern repeats and only the numeric factorisation is redone. The analysis is a function of
/// the pattern alone, so a hit gives the bits of a fresh analysis (any thread, any history).
class SymbolicCache {
 public:
  SparseLdlt& solver(const Eigen::SparseMatrix<double>& A) {
    const Eigen::Index n = A.cols(), nnz = A.nonZeros();
    const int* outer = A.outerIndexPtr();
    const int* inner = A.innerIndexPtr();
    std::uint64_t h = 1469598103934665603ull ^ static_cast<std::uint64_t>(n);
    auto mix = [&](std::uint64_t v) { h = (h ^ v) * 1099511628211ull; };
    for (Eigen::Index c = 0; c <= n; ++c) mix(static_cast<std::uint64_t>(outer[c]));
    for (Eigen::Index k = 0; k < nnz; ++k) mix(static_cast<std::uint64_t>(inner[k]));
    for (Entry& e : entries_)
      if (e.hash == h && e.outer.size() == std::size_t(n + 1) &&
          e.inner.size() == std::size_t(nnz) && std::equal(e.outer.begin(), e.outer.end(), outer) &&
          std::equal(e.inner.begin(), e.inner.end(), inner)) {
        e.used = ++clock_;
        return *e.ldlt;
      }
    if (entries_.size() >= kMax) {  // drop the least recently used
      auto old = std::min_element(entries_.begin(), entries_.end(),
                                  [](const Entry& a, const Entry& b) { return a.used < b.used; });
      entries_.erase(old);
    }
    Entry e;
    e.hash = h;
    e.outer.assign(outer, outer + n + 1);
    e.inner.assign(inner, inner + nnz);
    e.ldlt = std::make_unique<SparseLdlt>();
    e.ldlt->analyzePattern(A);
    e.used = ++clock_;
    entries_.push_back(std::move(e));
    return *entries_.back().ldlt;
  }

 private:
  static constexpr std::size_t kMax = 64;
  struct Entry {
    std::uint64_t hash = 0, used = 0;
    std::vector<int> outer, inner;
    std::unique_ptr<SparseLdlt> ldlt;
  };
  std::vector<Entry> entries_;
  std::uint64_t clock_ = 0;
};

SymbolicCache& symbolic_cache() {
  static thread_local SymbolicCache c;
  return c;
}

/// Islands up to this many unknowns are solved dense (LDLT), larger ones sparse.
constexpr int kDenseMax = 24;
}  // namespace

/// δ/δ_c at s³ = 0.55 on the JKR stable branch (δ/δ_c = 6^{1/3}(2s⁴ − 4s/3)): the lowest overlap an
/// island contact may reach.
Real island_min_overlap_ratio() {
  static const Real r = [] {
    const Real s = std::cbrt(0.55);
    return contact::kCbrt6 * (2 * s * s * s * s - 4.0 / 3.0 * s);
  }();
  return r;
}

bool DemSolver::islands_usable() const {
  return islands_ && islands_allowed(cfg_.choice);
}

long DemSolver::form_islands() {
  // Serial and in slot order: the same islands for any thread count.
  const std::size_t n = p_.size();
  ParticleStore& P = p_;
  analysis::UnionFind& uf = island_uf_;
  uf.reset(n);
  for (std::size_t k = 0; k < hist_.size(); ++k) {
    if (!hist_[k].active) continue;
    const auto i = static_cast<std::size_t>(nl_.pi[k]), j = static_cast<std::size_t>(nl_.pj[k]);
    if (mr_cand_[i] == 4 && mr_cand_[j] == 4)
      uf.unite(static_cast<std::int32_t>(i), static_cast<std::int32_t>(j));
  }
  // A component is an island when every member passed its gap test (mr_iok_), and when every
  // pair of candidates apart (not in contact) in two components is beyond both bounds plus reach
  // (pass 2 tested such pairs on their relative motion, right only within one island).
  std::vector<std::uint8_t>& bad = island_bad_;
  bad.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (mr_cand_[i] == 4 && !mr_iok_[i])
      bad[static_cast<std::size_t>(uf.find(std::int32_t(i)))] = 1;
  for (std::size_t k = 0; k < hist_.size(); ++k) {
    if (hist_[k].active) continue;
    const auto i = static_cast<std::size_t>(nl_.pi[k]), j = static_cast<std::size_t>(nl_.pj[k]);
    if (mr_cand_[i] != 4 || mr_cand_[j] != 4) continue;
    const auto ri = static_cast<std::size_t>(uf.find(std::int32_t(i))),
               rj = static_cast<std::size_t>(uf.find(std::int32_t(j)));
    if (ri == rj) continue;
    const Real gap = norm(pair_vector(static_cast<std::int64_t>(k))) - (P.r[i] + P.r[j]);
    if (!(gap > std::max(mr_d_[i] + mr_reach_[j], mr_d_[j] + mr_reach_[i]))) bad[ri] = bad[rj] = 1;
  }
  // Members grouped by island, islands in the order of their first (smallest) slot.
  std::vector<std::int32_t>& head = island_head_;  // per root: island index, -1 unassigned
  head.assign(n, -1);
  island_first_.assign(1, 0);
  island_.clear();
  std::vector<std::int32_t>& count = island_count_;
  count.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (mr_cand_[i] != 4) continue;
    const auto r = static_cast<std::size_t>(uf.find(std::int32_t(i)));
    if (bad[r]) {
      mr_cand_[i] = 0;  // busy
      continue;
    }
    if (head[r] < 0) head[r] = static_cast<std::int32_t>(count.size()), count.push_back(0);
    ++count[static_cast<std::size_t>(head[r])];
  }
  const std::size_t ni = count.size();
  island_first_.resize(ni + 1);
  island_first_[0] = 0;
  for (std::size_t c = 0; c < ni; ++c) island_first_[c + 1] = island_first_[c] + count[c];
  island_.resize(static_cast<std::size_t>(island_first_[ni]));
  std::vector<std::int64_t> fill(island_first_.begin(), island_first_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    if (mr_cand_[i] != 4) continue;
    const auto c =
        static_cast<std::size_t>(head[static_cast<std::size_t>(uf.find(std::int32_t(i)))]);
    island_[static_cast<std::size_t>(fill[c]++)] = static_cast<std::int32_t>(i);
    mr_cand_[i] = 3;
  }
  return static_cast<long>(island_.size());
}

void DemSolver::solve_islands(Real Ts, Real& maxd2) {
  ParticleStore& P = p_;
  const std::size_t ni = island_first_.size() - 1;
  if (ni == 0 || island_.empty()) return;
  const Real dt = cfg_.dt, h = Ts;
  const Real tv = Ts - 0.5 * dt;  // the velocity's time: the plain second half kick follows
  const int D = cfg_.dimension == 2 ? 2 : 3;
  const bool drag = drag_on_, damp = cfg_.choice.damping;
  const std::size_t n_ext = std::min(ext_[0].size(), P.size());
  const V3 g = cfg_.gravity;
  const Real lo_ratio = island_min_overlap_ratio();
  const contact::ContactMaterial& mat = cfg_.pair;
  const std::int64_t* first = nl_.first.data();
  const std::int64_t* in_first = nl_.in_first.data();
  const std::int32_t* in_pair = nl_.in_pair.data();
  long rejects = 0, excess = 0;
  Real m2 = 0;
  const int team = island_.size() >= kStepParallelMin ? team_.size : 1;
  for (std::size_t c = 0; c < ni; ++c)
    for (auto q = island_first_[c]; q < island_first_[c + 1]; ++q)
      mr_loc_[static_cast<std::size_t>(island_[static_cast<std::size_t>(q)])] =
          static_cast<std::int32_t>(q - island_first_[c]);
  detail::run_team(team, [&] {
    Eigen::MatrixXd A;
    Eigen::VectorXd b, v;
    std::vector<Eigen::Triplet<double>> trip;
    Eigen::SparseMatrix<double> As;
    SymbolicCache& cache = symbolic_cache();
    Eigen::LDLT<Eigen::MatrixXd> dense;
#pragma omp for schedule(dynamic, 4) reduction(+ : rejects, excess) reduction(max : m2)
    for (std::size_t c = 0; c < ni; ++c) {
      const std::int64_t q0 = island_first_[c], nc = island_first_[c + 1] - q0;
      const int N = static_cast<int>(nc) * D;
      const bool use_dense = N <= kDenseMax;
      if (use_dense) {
        A.setZero(N, N);
      } else {
        trip.clear();
      }
      b.setZero(N);
      // The lower triangle only: both LDLT factorisations read nothing else.
      auto add = [&](int r, int col, double val) {
        if (r < col) return;
        if (use_dense)
          A(r, col) += val;
        else
          trip.emplace_back(r, col, val);
      };
      // Members: inertia, drag, body and hook forces.
      for (std::int64_t a = 0; a < nc; ++a) {
        const auto i = static_cast<std::size_t>(island_[static_cast<std::size_t>(q0 + a)]);
        const Real m = P.m[i], K = drag ? drag_[0][i] : 0.0;
        const Real vi[3] = {P.vx[i], P.vy[i], P.vz[i]};
        const Real u[3] = {drag ? drag_[1][i] : 0.0, drag ? drag_[2][i] : 0.0,
                           drag ? drag_[3][i] : 0.0};
        const Real G[3] = {m * g.x, m * g.y, m * g.z};
        for (int d = 0; d < D; ++d) {
          const int r = static_cast<int>(a) * D + d;
          add(r, r, m / h + K);
          b(r) += m / h * vi[d] + G[d] + K * u[d] + (i < n_ext ? ext_[d][i] : 0.0);
        }
      }
      // Contacts: each active pair once (from its first particle if that is a member, else from
      // the member it anchors to a frozen particle).
      auto contact = [&](std::int64_t k, std::size_t i, std::size_t j, bool i_first) {
        const PairConst& pc = mono_ ? mono_c_ : pc_[static_cast<std::size_t>(k)];
        const V3 s = nl_.shift[nl_.shift_code[k]];
        // d from i to j (the shift applies to the second particle of the pair)
        V3 dv{P.x[j] - P.x[i], P.y[j] - P.y[i], P.z[j] - P.z[i]};
        dv = i_first ? dv + s : dv - s;
        const Real dist = norm(dv);
        const V3 nn = (1.0 / dist) * dv;
        const Real delta = P.r[i] + P.r[j] - dist;
        const contact::JkrConstants& jc = pc.jkr;
        const Real sr = contact::jkr_root_s(delta, jc, hist_[static_cast<std::size_t>(k)].a);
        const Real Fe = jc.F_c * contact::jkr_force_ratio_s(sr);
        const Real kn = contact::jkr_stiffness_s(sr, jc);
        const Real eta = damp ? mat.alpha * std::sqrt(pc.m * 4.0 / 3.0 * mat.E * jc.a0) * sr : 0.0;
        const Real n3[3] = {nn.x, nn.y, nn.z};
        const Real geo = Fe / dist;
        const bool jm = mr_cand_[j] == 3;
        const int ai = mr_loc_[i] * D, aj = jm ? mr_loc_[j] * D : 0;
        for (int r = 0; r < D; ++r) {
          // elastic force on i: −F_e n (the partner gets +F_e n)
          b(ai + r) -= Fe * n3[r];
          if (jm) b(aj + r) += Fe * n3[r];
          for (int col = 0; col < D; ++col) {
            const Real nn_rc = n3[r] * n3[col];
            const Real e = h * (kn * nn_rc - geo * ((r == col ? 1.0 : 0.0) - nn_rc)) + eta * nn_rc;
            add(ai + r, ai + col, e);
            if (jm) {
              add(aj + r, aj + col, e);
              add(ai + r, aj + col, -e);
              add(aj + r, ai + col, -e);
            }
          }
        }
      };
      for (std::int64_t a = 0; a < nc; ++a) {
        const auto i = static_cast<std::size_t>(island_[static_cast<std::size_t>(q0 + a)]);
        for (std::int64_t k = first[i]; k < first[i + 1]; ++k)
          if (hist_[static_cast<std::size_t>(k)].active)
            contact(k, i, static_cast<std::size_t>(nl_.pj[k]), true);
        for (std::int64_t p = in_first[i]; p < in_first[i + 1]; ++p) {
          const std::int64_t k = in_pair[p];
          const auto j = static_cast<std::size_t>(nl_.pi[k]);
          if (hist_[static_cast<std::size_t>(k)].active && mr_cand_[j] != 3)
            contact(k, i, j, false);  // anchored to a frozen first particle
        }
      }
      bool ok;
      if (use_dense) {
        dense.compute(A);
        ok = dense.info() == Eigen::Success;
        if (ok) v = dense.solve(b);
      } else {
        As.resize(N, N);
        As.setFromTriplets(trip.begin(), trip.end());
        SparseLdlt& sparse = cache.solver(As);
        sparse.factorize(As);
        ok = sparse.info() == Eigen::Success;
        if (ok) v = sparse.solve(b);
      }
      ok = ok && v.allFinite();
      // Apply: x' = x + h v'; the velocity half a sub-step before Ts along the step's constant
      // acceleration (v' − v)/h (the second half kick that follows brings it back to v').
      for (std::int64_t a = 0; a < nc; ++a) {
        const auto i = static_cast<std::size_t>(island_[static_cast<std::size_t>(q0 + a)]);
        Real* X[3] = {&P.x[i], &P.y[i], &P.z[i]};
        Real* V[3] = {&P.vx[i], &P.vy[i], &P.vz[i]};
        Real* V0[3] = {&P.v0x[i], &P.v0y[i], &P.v0z[i]};
        Real disp2 = 0;
        for (int d = 0; d < D; ++d) {
          const Real vn = ok ? v(static_cast<int>(a) * D + d) : *V[d];
          const Real acc = (vn - *V[d]) / h;
          *X[d] += h * vn;
          disp2 += h * vn * h * vn;
          *V[d] = vn - 0.5 * dt * acc;
          *V0[d] = vn - dt * acc;
        }
        if (D == 2) *V0[2] = *V[2];
        const Real hI = tv * P.inv_I[i];
        P.wx[i] += hI * P.tx[i], P.wy[i] += hI * P.ty[i], P.wz[i] += hI * P.tz[i];
        if (drag) {
          const Real K = drag_[0][i];
          if (K != 0) {
            P.jx[i] += K * tv * (drag_[1][i] - P.vx[i]);
            P.jy[i] += K * tv * (drag_[2][i] - P.vy[i]);
            if (D == 3) P.jz[i] += K * tv * (drag_[3][i] - P.vz[i]);
            P.kdt[i] += K * tv;
          }
          if (i < n_ext) {
            P.jx[i] += tv * ext_[0][i];
            P.jy[i] += tv * ext_[1][i];
            if (D == 3) P.jz[i] += tv * ext_[2][i];
          }
        }
        posr_[i] = PosR{P.x[i], P.y[i], P.z[i], P.r[i]};
        const Real dx = P.x[i] - P.xb[i], dy = P.y[i] - P.yb[i], dz = P.z[i] - P.zb[i];
        m2 = std::max(m2, dx * dx + dy * dy + dz * dz);
        if (!ok) ++rejects;
        if (std::sqrt(disp2) > mr_d_[i]) ++excess;
      }
      // Every contact still in the band (checked from each member's first-list pairs and its
      // anchors).
      for (std::int64_t a = 0; a < nc; ++a) {
        const auto i = static_cast<std::size_t>(island_[static_cast<std::size_t>(q0 + a)]);
        auto band = [&](std::int64_t k) {
          const auto pi = static_cast<std::size_t>(nl_.pi[k]),
                     pj = static_cast<std::size_t>(nl_.pj[k]);
          const PairConst& pc = mono_ ? mono_c_ : pc_[static_cast<std::size_t>(k)];
          return P.r[pi] + P.r[pj] - norm(pair_vector(k)) >= lo_ratio * pc.jkr.delta_c;
        };
        for (std::int64_t k = first[i]; k < first[i + 1]; ++k) {
          const auto j = static_cast<std::size_t>(nl_.pj[k]);
          if (hist_[static_cast<std::size_t>(k)].active) {
            if (!band(k)) ++rejects;
          } else if (!pair_fixed(k)) {  // apart (a member or not): still apart
            if (!(norm(pair_vector(k)) > P.r[i] + P.r[j])) ++rejects;
          }
        }
        for (std::int64_t p = in_first[i]; p < in_first[i + 1]; ++p) {
          const std::int64_t k = in_pair[p];
          const auto j = static_cast<std::size_t>(nl_.pi[k]);
          if (hist_[static_cast<std::size_t>(k)].active) {
            if (mr_cand_[j] != 3 && !band(k)) ++rejects;
          } else if (mr_cand_[j] != 3 && !pair_fixed(k)) {  // apart from a non-member too
            if (!(norm(pair_vector(k)) > P.r[i] + P.r[j])) ++rejects;
          }
        }
      }
    }
  });
  mr_.island_rejects += rejects;
  mr_.island_excess += excess;
  maxd2 = std::max(maxd2, m2);
}

}  // namespace lbdem::dem
