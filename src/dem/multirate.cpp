// Multi-rate integration (docs/dem.md, "Multi-rate sub-steps", issue 8): within the sub-steps of
// one loop step the drag (K, u) and the hook's other forces of a particle are constant (the
// coupling freezes its fields within a fluid step; Stokes K does not depend on v), so a particle
// without contact partners follows an exact, known flight. advance() lets such "free" particles
// take that flight in one go and integrates only the "busy" ones (in or near contact) at the
// contact step.
//
// Safety (no missed contact): a free particle's displacement over the window is bounded by
// d_i = T·max(|v|, |v_∞|) (its velocity is a convex combination of v and v_∞ = u + F/K; K = 0:
// |v| T + |F| T²/2m). It is free only if, for every listed partner j, the gap exceeds d_i plus
// the partner's reach (max(d_j, a_j), a_j = 2|v_j| T + 10⁻³ r_j), its wall gaps exceed d_i, and
// its displacement since the last build stays below skin/2 (pairs not listed are then out of
// reach, as in the plain step). A busy particle gets the allowance min_j(gap − d_j) over its
// free partners: when it moves further, or a rebuild or an outlet crossing is due, the window
// ends at that sub-step and every free particle catches up to the same time before the forces
// of all particles are evaluated.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "lbdem/dem/dem_solver.hpp"
#include "lbdem/dem/drag_kick.hpp"
#include "team.hpp"

namespace lbdem::dem {

namespace {
using detail::Clock;
using detail::seconds;
/// Reach floor of a busy particle (fraction of its radius): room for the small motions of a
/// particle in contact before its window has to end.
constexpr Real kReachFloor = 1e-3;
/// A window needs at least this share of free particles (else plain steps: the bookkeeping
/// would cost more than it saves).
constexpr double kMinFreeShare = 0.125;
}  // namespace

void DemSolver::advance(long m) {
  if (m <= 0) return;
  step();  // the first sub-step: plain (the hook evaluates this loop step's fields here)
  long left = m - 1;
  while (left > 0) {
    const std::size_t n = p_.size();
    // A window needs the arrays of the last evaluation for the whole window: no hook call, no
    // rebuild, a velocity-independent drag.
    const bool ok = multirate_ && left >= 2 && !need_rebuild_ && nl_.first.size() == n + 1 &&
                    ext_[0].size() == (external_ ? n : 0) && !hook_call_needed() &&
                    (!drag_on_ || drag_[0].size() == n);
    if (!ok) {
      step();
      --left;
      continue;
    }
    left -= multirate_window(left);
  }
}

bool DemSolver::classify_window(Real T) {
  const std::size_t n = p_.size();
  ParticleStore& P = p_;
  mr_cand_.assign(n, 0);
  mr_d_.assign(n, 0);
  mr_reach_.assign(n, 0);
  const Real lim = 0.5 * cfg_.skin;
  const bool drag = drag_on_, two_d = cfg_.dimension == 2, remove_x = cfg_.remove_outside_x;
  const Real xlo = cfg_.lo[0], xhi = cfg_.hi[0];
  const int nw = P.n_walls;
  const std::int64_t* first = nl_.first.data();
  const std::int64_t* in_first = nl_.in_first.data();
  const std::int32_t* in_pair = nl_.in_pair.data();
  const int team = n >= kStepParallelMin ? team_.size : 1;
  auto pair_gap = [&](std::int64_t k) {
    const auto i = static_cast<std::size_t>(nl_.pi[k]), j = static_cast<std::size_t>(nl_.pj[k]);
    const V3 s = nl_.shift[nl_.shift_code[k]];
    const V3 d{P.x[j] + s.x - P.x[i], P.y[j] + s.y - P.y[i], P.z[j] + s.z - P.z[i]};
    return norm(d) - (P.r[i] + P.r[j]);
  };
  auto never = [&](std::int64_t k) { return !mono_ && pc_[static_cast<std::size_t>(k)].m == 0; };
  long n_free = 0, n_cand = 0;
  detail::run_team(team, [&] {
  // 1. Candidates: no contact, a bounded flight that stays inside the skin, the walls and the
  //    open ends.
#pragma omp for schedule(static) reduction(+ : n_cand)
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t fl = P.flags[i];
      const V3 v{P.vx[i], P.vy[i], P.vz[i]};
      const Real speed = norm(v), r = P.r[i];
      Real reach = 2 * speed * T + kReachFloor * r;
      bool cand = !(fl & kRemove);
      for (std::int64_t k = first[i]; cand && k < first[i + 1]; ++k)
        cand = !hist_[static_cast<std::size_t>(k)].active && !touch_[static_cast<std::size_t>(k)];
      for (std::int64_t q = in_first[i]; cand && q < in_first[i + 1]; ++q) {
        const auto k = static_cast<std::size_t>(in_pair[q]);
        cand = !hist_[k].active && !touch_[k];
      }
      for (int w = 0; cand && w < nw; ++w)
        cand = !P.wall_hist[i * static_cast<std::size_t>(nw) + static_cast<std::size_t>(w)].active;
      Real d = 0;
      if (cand) {
        if (fl & kFrozen) {
          d = 0;
        } else if (fl & kDriven) {
          d = speed * T;
        } else {
          const V3 F{P.fx[i], P.fy[i], two_d ? 0.0 : P.fz[i]};
          const Real K = drag ? drag_[0][i] : 0.0;
          if (K > 0) {
            V3 vinf{drag_[1][i] + F.x / K, drag_[2][i] + F.y / K,
                    two_d ? v.z : drag_[3][i] + F.z / K};
            d = std::max(speed, norm(vinf)) * T;
          } else {
            d = speed * T + 0.5 * norm(F) * P.inv_m[i] * T * T;
          }
        }
        d = d * (1 + 1e-6) + 1e-9 * r;
        const V3 x{P.x[i], P.y[i], P.z[i]};
        const V3 db{x.x - P.xb[i], x.y - P.yb[i], x.z - P.zb[i]};
        cand = std::isfinite(d) && norm(db) + d < lim;
        if (cand && remove_x) cand = x.x - d >= xlo && x.x + d <= xhi;
        for (int w = 0; cand && w < nw; ++w)
          cand = -wall_geometry(cfg_.walls[static_cast<std::size_t>(w)], x, r).delta > d;
        reach = std::max(reach, d);
      }
      mr_cand_[i] = cand ? 1 : 0;
      mr_d_[i] = d;
      mr_reach_[i] = reach;
      n_cand += cand ? 1 : 0;
    }
    // Too few candidates for a window (an aggregated or clogged channel): decline before the
    // gap pass (every thread reads the same reduced count after the loop's barrier).
    if (n_cand == 0 || static_cast<double>(n_cand) < kMinFreeShare * static_cast<double>(n)) return;
      // 2. Free: every listed partner beyond d_i + its reach (a candidate that ends busy keeps
      //    its reach, so one pass decides).
#pragma omp for schedule(static) reduction(+ : n_free)
    for (std::size_t i = 0; i < n; ++i) {
      if (!mr_cand_[i]) continue;
      bool ok = true;
      const Real d = mr_d_[i];
      for (std::int64_t k = first[i]; ok && k < first[i + 1]; ++k)
        ok = never(k) || pair_gap(k) > d + mr_reach_[static_cast<std::size_t>(nl_.pj[k])];
      for (std::int64_t q = in_first[i]; ok && q < in_first[i + 1]; ++q) {
        const std::int64_t k = in_pair[q];
        ok = never(k) || pair_gap(k) > d + mr_reach_[static_cast<std::size_t>(nl_.pi[k])];
      }
      // 2 marks "free" (read in pass 3 only as == 2, written for i alone: no race on 1 vs 2
      // decisions of other slots, which read mr_reach_ and mr_d_ only)
      if (ok) mr_cand_[i] = 2, ++n_free;
    }
  });
  if (n_free == 0 || static_cast<double>(n_free) < kMinFreeShare * double(n)) return false;
  busy_.clear();
  free_.clear();
  for (std::size_t i = 0; i < n; ++i)
    (mr_cand_[i] == 2 ? free_ : busy_).push_back(static_cast<std::int32_t>(i));
  const std::size_t na = busy_.size();
  mr_allow2_.assign(na, 0);
  mr_x0_.resize(na);
  // 3. Allowance of each busy particle: the smallest gap − d_j over its free partners.
  detail::run_team(team, [&] {
#pragma omp for schedule(static)
    for (std::size_t q = 0; q < na; ++q) {
      const auto i = static_cast<std::size_t>(busy_[q]);
      Real allow = std::numeric_limits<Real>::infinity();
      for (std::int64_t k = first[i]; k < first[i + 1]; ++k) {
        const auto j = static_cast<std::size_t>(nl_.pj[k]);
        if (mr_cand_[j] == 2 && !never(k)) allow = std::min(allow, pair_gap(k) - mr_d_[j]);
      }
      for (std::int64_t p = in_first[i]; p < in_first[i + 1]; ++p) {
        const std::int64_t k = in_pair[p];
        const auto j = static_cast<std::size_t>(nl_.pi[k]);
        if (mr_cand_[j] == 2 && !never(k)) allow = std::min(allow, pair_gap(k) - mr_d_[j]);
      }
      mr_allow2_[q] = allow * allow;
      mr_x0_[q] = {P.x[i], P.y[i], P.z[i]};
    }
  });
  return true;
}

void DemSolver::sync_free(Real Ts, bool whole, Real& maxd2) {
  ParticleStore& P = p_;
  // The velocity's time: Ts, or half a sub-step earlier when the plain second half kick follows.
  const Real tv = whole ? Ts : Ts - 0.5 * cfg_.dt;
  const bool drag = drag_on_, two_d = cfg_.dimension == 2;
  const std::size_t nf = free_.size();
  const std::size_t n_ext = std::min(ext_[0].size(), P.size());
  const int team = nf >= kStepParallelMin ? team_.size : 1;
  detail::run_team(team, [&] {
    DragFactorMemo memo;  // per thread: one pair of factors for particles alike
#pragma omp for schedule(static) reduction(max : maxd2)
    for (std::size_t q = 0; q < nf; ++q) {
      const auto i = static_cast<std::size_t>(free_[q]);
      const Real K = drag ? drag_[0][i] : 0.0;
      const V3 u = drag ? V3{drag_[1][i], drag_[2][i], drag_[3][i]} : V3{};
      const V3 v0{P.vx[i], P.vy[i], P.vz[i]};
      P.v0x[i] = v0.x, P.v0y[i] = v0.y, P.v0z[i] = v0.z;  // frozen, driven: v^n = v
      if (P.flags[i] & (kFrozen | kDriven)) {
        // Not kicked (frozen: v = 0, driven: constant v); the drag still exchanges momentum.
        P.x[i] += Ts * v0.x, P.y[i] += Ts * v0.y, P.z[i] += Ts * v0.z;
        if (drag && K != 0) {
          P.jx[i] += K * tv * (u.x - v0.x);
          P.jy[i] += K * tv * (u.y - v0.y);
          if (!two_d) P.jz[i] += K * tv * (u.z - v0.z);
          P.kdt[i] += K * tv;
        }
      } else {
        const V3 F{P.fx[i], P.fy[i], P.fz[i]};
        const Real im = P.inv_m[i];
        const Real c = memo.kick(K, tv * im), e = memo.drift(K, Ts, im);
        auto flight = [&](Real x, Real v, Real f, Real uu) {
          return x + Ts * v + e * (K != 0 ? f + K * (uu - v) : f);
        };
        P.x[i] = flight(P.x[i], v0.x, F.x, u.x);
        P.y[i] = flight(P.y[i], v0.y, F.y, u.y);
        // 2D: no drag along z and F_z = 0 (v_z = 0 stays exact)
        P.z[i] = two_d ? P.z[i] + Ts * v0.z : flight(P.z[i], v0.z, F.z, u.z);
        const V3 v1{drag_kick(v0.x, F.x, K, u.x, c), drag_kick(v0.y, F.y, K, u.y, c),
                    two_d ? v0.z + c * F.z : drag_kick(v0.z, F.z, K, u.z, c)};
        P.vx[i] = v1.x, P.vy[i] = v1.y, P.vz[i] = v1.z;
        if (!whole) {
          // v^n of the sub-step that ends at Ts (the dashpot's predictor, were a contact to form
          // in the evaluation that follows): the flight's velocity at Ts - h.
          const Real tn = Ts - cfg_.dt, cn = drag_kick_factor(K, tn * im);
          P.v0x[i] = drag_kick(v0.x, F.x, K, u.x, cn);
          P.v0y[i] = drag_kick(v0.y, F.y, K, u.y, cn);
          P.v0z[i] = two_d ? v0.z + cn * F.z : drag_kick(v0.z, F.z, K, u.z, cn);
        }
        const Real hI = tv * P.inv_I[i];
        P.wx[i] += hI * P.tx[i], P.wy[i] += hI * P.ty[i], P.wz[i] += hI * P.tz[i];
        if (drag && K != 0) {
          const Real m = P.m[i];
          P.jx[i] += drag_kick_impulse(m, v0.x, v1.x, F.x, tv);
          P.jy[i] += drag_kick_impulse(m, v0.y, v1.y, F.y, tv);
          if (!two_d) P.jz[i] += drag_kick_impulse(m, v0.z, v1.z, F.z, tv);
          P.kdt[i] += K * tv;
        }
      }
      if (drag && i < n_ext) {  // the hook's other forces: their impulse
        P.jx[i] += tv * ext_[0][i];
        P.jy[i] += tv * ext_[1][i];
        if (!two_d) P.jz[i] += tv * ext_[2][i];
      }
      posr_[i] = PosR{P.x[i], P.y[i], P.z[i], P.r[i]};
      const Real dx = P.x[i] - P.xb[i], dy = P.y[i] - P.yb[i], dz = P.z[i] - P.zb[i];
      maxd2 = std::max(maxd2, dx * dx + dy * dy + dz * dz);
    }
  });
}

long DemSolver::multirate_window(long L) {
  const auto t0 = Clock::now();
  const Real dt = cfg_.dt;
  const bool ok = classify_window(static_cast<Real>(L) * dt);
  times_.multirate += seconds(t0, Clock::now());
  if (!ok) {
    ++mr_.declined;
    for (long k = 0; k < L; ++k) step();
    return L;
  }
  ++mr_.windows;
  const std::size_t na = busy_.size(), n = p_.size();
  const std::int32_t* act = busy_.data();
  const Real lim2 = 0.25 * cfg_.skin * cfg_.skin;
  const bool drag = drag_on_, remove_x = cfg_.remove_outside_x;
  if (kick_c_.size() < n) kick_c_.resize(n);
  const int team = na >= kStepParallelMin ? team_.size : 1;
  for (long s = 1; s <= L; ++s) {
    const auto ts = Clock::now();
    const bool last = s == L;
    Real maxd2 = 0;
    int viol = 0, leave = 0;
    bool split = false;
    froze_flag_ = 0;
    probe_hit_flag_ = 0;
    Clock::time_point t1 = ts;
    detail::run_team(team, [&] {
      if (drag)
        first_kick_drag(maxd2, act, na);
      else
        kick_drift(maxd2, act, na);
#pragma omp for schedule(static) reduction(max : viol)
      for (std::size_t q = 0; q < na; ++q) {
        const auto i = static_cast<std::size_t>(act[q]);
        const Real dx = p_.x[i] - mr_x0_[q][0], dy = p_.y[i] - mr_x0_[q][1],
                   dz = p_.z[i] - mr_x0_[q][2];
        if (dx * dx + dy * dy + dz * dz > mr_allow2_[q]) viol = 1;
      }
      if (remove_x) {
#pragma omp single
        leave = mark_outside_x(act, na);
      }
      const bool sp = last || need_rebuild_ || leave || viol || maxd2 > lim2;
#pragma omp master
      {
        split = sp;
        t1 = Clock::now();
      }
      if (!sp) force_team(true, act, na);
    });
    time_ += dt;
    ++steps_;
    ++times_.steps;
    times_.integrate += seconds(ts, t1);
    if (split) {
      const auto t2 = Clock::now();
      const Real Ts = static_cast<Real>(s) * dt;
      // The clean end (last sub-step, nothing due): the free particles fly to Ts whole (their
      // forces need no evaluation: no contact can reach them), and the busy ones finish their
      // sub-step alone, seeing the free partners at their new places. Otherwise every particle
      // is evaluated: the free ones fly to Ts with their velocity half a sub-step earlier.
      const bool clean = last && !need_rebuild_ && !leave && !viol && maxd2 <= lim2;
      Real maxf = 0;
      sync_free(Ts, clean, maxf);
      const int leave_free = remove_x ? mark_outside_x(free_.data(), free_.size()) : 0;
      const auto t3 = Clock::now();
      times_.multirate += seconds(t2, t3);
      mr_.busy += static_cast<double>(s) * static_cast<double>(na);
      mr_.free += static_cast<double>(s) * static_cast<double>(free_.size());
      if (clean) {
        // (The classification keeps every free flight inside the skin and the open ends; were
        // it not so by rounding, the next step's checks rebuild.)
        if (leave_free || maxf > lim2) need_rebuild_ = true;
        froze_flag_ = 0;
        probe_hit_flag_ = 0;
        detail::run_team(team, [&] { force_team(true, act, na); });
        if (froze_flag_) need_rebuild_ = true;
        wall_probe_active_ = probe_hit_flag_ != 0;
        times_.contacts += seconds(t3, Clock::now());
        return s;
      }
      if (need_rebuild_ || leave || leave_free || std::max(maxd2, maxf) > lim2) {
        rebuild();
        times_.neighbors += seconds(t3, Clock::now());
      }
      compute_forces(true);  // every particle: the free ones' second half kick included
      if (!last) ++mr_.early;
      return s;
    }
    if (froze_flag_) need_rebuild_ = true;
    wall_probe_active_ = probe_hit_flag_ != 0;
    times_.contacts += seconds(t1, Clock::now());
  }
  return L;  // not reached: the last sub-step always splits
}

}  // namespace lbdem::dem
