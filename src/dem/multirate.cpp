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
// the partner's reach (max(d_j, a_j), a_j = 2|v_j| T + 10⁻³ r_j) — or, when j is free too, the
// two flights' relative reach |v_∞i − v_∞j| T + e_i + e_j (each flight is x0 + v_∞ t plus a
// transient of at most |v − v_∞| min(T, m/K)): in a shear flow neighbours move together —,
// its wall gaps exceed d_i, and its displacement since the last build stays below skin/2 (pairs
// not listed are then out of reach, as in the plain step). A busy particle gets the allowance
// min_j(gap − d_j) over its free partners: when it moves further, or a rebuild or an outlet
// crossing is due, the window ends at that sub-step and every free particle catches up to the same
// time before the forces of all particles are evaluated.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "lbdem/dem/contact/kernels/jkr.hpp"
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
/// Share of the particles that only their displacement since the last build keeps from being
/// free or in an island above which the window rebuilds first.
constexpr double kSkinShare = 0.05;
/// A window with more busy particles than this share is tried again shorter (islands only).
constexpr double kBusyShare = 0.1;
/// An island member's net force (its contacts' sum included) at most this share of its
/// contacts' pull-off force F_c: an aggregate in quasi-static balance with the flow, not one
/// being pulled apart. Above kIslandLoadFree of F_c the band test also takes the displacement
/// F/k the load makes (at φ = 15 the drag on a doublet's member is comparable with F_c and the
/// members' net forces are 0.05–0.5 F_c; at φ = 15 000 ~10⁻³ F_c).
constexpr double kIslandLoad = 0.5;
constexpr double kIslandLoadFree = 0.05;
}  // namespace

void DemSolver::advance(long m) {
  if (m <= 0) return;
  step();  // the first sub-step: plain (the hook evaluates this loop step's fields here)
  long left = m - 1;
  mr_cap_ = left;  // the window's length; shortened by a busy window, doubled back after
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
    left -= multirate_window(std::min(left, mr_cap_));
  }
}

bool DemSolver::classify_window(Real T) {
  const std::size_t n = p_.size();
  ParticleStore& P = p_;
  mr_cand_.assign(n, 0);
  mr_d_.assign(n, 0);
  mr_reach_.assign(n, 0);
  mr_vinf_.assign(3 * n, 0);
  mr_e_.assign(n, -1);  // < 0: not a free candidate (the pair test uses the reach)
  const bool islands = islands_usable();
  if (islands) mr_iok_.assign(n, 0), mr_loc_.resize(n);
  const Real lo_overlap = island_min_overlap_ratio();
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
    return norm(pair_vector(k)) - (P.r[i] + P.r[j]);
  };
  // How far two free flights can move relative to each other within the window (both free
  // candidates: mr_e_ ≥ 0)
  auto relative_reach = [&](std::size_t i, std::size_t j) {
    const Real* a = &mr_vinf_[3 * i];
    const Real* b = &mr_vinf_[3 * j];
    return norm(V3{a[0] - b[0], a[1] - b[1], a[2] - b[2]}) * T * (1 + 1e-6) + mr_e_[i] + mr_e_[j];
  };
  long n_free = 0, n_cand = 0, n_skin = 0, n_skin_island = 0;
  detail::run_team(team, [&] {
  // 1. Candidates: no contact, a bounded flight that stays inside the skin, the walls and the
  //    open ends. With implicit aggregates, a particle whose contacts are all adhered (active,
  //    no onset pending, partners neither driven nor leaving) and that has no wall contact is an
  //    island candidate (4) under the same flight tests, with twice the flight bound plus the
  //    reach floor (its contact forces change within the window).
#pragma omp for schedule(static) reduction(+ : n_cand, n_skin, n_skin_island)
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t fl = P.flags[i];
      const V3 v{P.vx[i], P.vy[i], P.vz[i]};
      const Real speed = norm(v), r = P.r[i];
      Real reach = 2 * speed * T + kReachFloor * r;
      bool cand = !(fl & kRemove);
      bool isl = islands && !(fl & (kRemove | kFrozen | kDriven));
      bool adhered = false;  // at least one active contact
      auto look = [&](std::size_t k, std::size_t j) {
        const ContactHistory& hk = hist_[k];
        if (hk.active) {
          cand = false;
          adhered = true;
          if (hk.pending != 0 || (P.flags[j] & (kDriven | kRemove))) isl = false;
        } else if (touch_[k]) {
          cand = isl = false;
        }
      };
      for (std::int64_t k = first[i]; (cand || isl) && k < first[i + 1]; ++k)
        look(static_cast<std::size_t>(k), static_cast<std::size_t>(nl_.pj[k]));
      for (std::int64_t q = in_first[i]; (cand || isl) && q < in_first[i + 1]; ++q) {
        const auto k = static_cast<std::size_t>(in_pair[q]);
        look(k, static_cast<std::size_t>(nl_.pi[k]));
      }
      for (int w = 0; (cand || isl) && w < nw; ++w)
        if (P.wall_hist[i * static_cast<std::size_t>(nw) + static_cast<std::size_t>(w)].active)
          cand = isl = false;
      isl = isl && adhered;
      Real d = 0;
      V3 vf{};      // the flight's v∞ (frozen: 0, driven: v)
      Real e = -1;  // its bound on |x − x0 − v∞ t| (< 0: no such split)
      if (cand || isl) {
        if (fl & kFrozen) {
          d = 0, e = 0;
        } else if (fl & kDriven) {
          d = speed * T, vf = v, e = 0;
        } else {
          const V3 F{P.fx[i], P.fy[i], two_d ? 0.0 : P.fz[i]};
          const Real K = drag ? drag_[0][i] : 0.0;
          if (K > 0) {
            V3 vinf{drag_[1][i] + F.x / K, drag_[2][i] + F.y / K,
                    two_d ? v.z : drag_[3][i] + F.z / K};
            d = std::max(speed, norm(vinf)) * T;
            // x(t) = x0 + v∞ t + (v0 − v∞) τ (1 − e^{−t/τ}), τ = m/K: the last term is at most
            // |v0 − v∞| min(t, τ)
            const Real tau = 1 / (K * P.inv_m[i]);
            vf = vinf;
            e = norm(V3{v.x - vinf.x, v.y - vinf.y, v.z - vinf.z}) * std::min(T, tau);
          } else {
            d = speed * T + 0.5 * norm(F) * P.inv_m[i] * T * T;
          }
        }
        d = isl ? 2 * d + kReachFloor * r : d * (1 + 1e-6) + 1e-9 * r;
        const V3 x{P.x[i], P.y[i], P.z[i]};
        const V3 db{x.x - P.xb[i], x.y - P.yb[i], x.z - P.zb[i]};
        bool in = std::isfinite(d) && norm(db) + d < lim;
        if (!in && std::isfinite(d) && d < lim) {  // a rebuild would make it a candidate
          ++n_skin;
          if (isl) ++n_skin_island;
        }
        if (in && remove_x) in = x.x - d >= xlo && x.x + d <= xhi;
        for (int w = 0; in && w < nw; ++w)
          in = -wall_geometry(cfg_.walls[static_cast<std::size_t>(w)], x, r).delta > d;
        cand = cand && in;
        isl = isl && in;
        if (cand || isl) reach = std::max(reach, d);
      }
      mr_cand_[i] = cand ? 1 : isl ? 4 : 0;
      mr_d_[i] = d;
      mr_reach_[i] = reach;
      if (cand && e >= 0) {
        mr_vinf_[3 * i] = vf.x, mr_vinf_[3 * i + 1] = vf.y, mr_vinf_[3 * i + 2] = vf.z;
        mr_e_[i] = e * (1 + 1e-6) + 1e-9 * r;
      }
      n_cand += (cand || isl) ? 1 : 0;
    }
    // Too few candidates for a window (an aggregated or clogged channel): decline before the
    // gap pass (every thread reads the same reduced count after the loop's barrier).
    if (n_cand == 0 || static_cast<double>(n_cand) < kMinFreeShare * static_cast<double>(n)) return;
      // 2. Free: every listed partner beyond d_i + its reach (a candidate that ends busy keeps
      //    its reach, so one pass decides).
#pragma omp for schedule(static) reduction(+ : n_free)
    for (std::size_t i = 0; i < n; ++i) {
      if (mr_cand_[i] == 4) {
        // Island candidate: every active contact's partner a candidate or frozen (an anchor),
        // its overlap above the band for any motion within both bounds; every other listed
        // pair beyond the bound plus the partner's reach. (Partners of active contacts are
        // never free candidates, so mr_cand_ is read only where pass 2 does not write.)
        bool ok = true;
        const Real d = mr_d_[i];
        auto test = [&](std::int64_t k, std::size_t j) {
          const bool active = hist_[static_cast<std::size_t>(k)].active;
          if (!active && mr_cand_[j] != 4) return pair_fixed(k) || pair_gap(k) > d + mr_reach_[j];
          if (active && !(mr_cand_[j] == 4 || (P.flags[j] & kFrozen))) return false;
          // The pair's relative motion over the window from its relative velocity: the normal
          // part moves the overlap, the tangential one only to second order (|v T|²/dist). A
          // contact holds its partners against a slowly changing load (the drag differences),
          // so the load, not a terminal velocity, is what may change it: the member's net force
          // must stay below half the pull-off force (a load near pull-off is resolved at the
          // contact step), and above 5 % of it the overlap it moves counts in the band.
          const auto ii = static_cast<std::size_t>(nl_.pi[k]),
                     jj = static_cast<std::size_t>(nl_.pj[k]);
          const V3 dx = pair_vector(k);
          const Real dist = norm(dx);
          const V3 a{P.vx[ii] - P.vx[jj], P.vy[ii] - P.vy[jj], P.vz[ii] - P.vz[jj]};
          const Real move = norm(a) * T, nmove = std::fabs(dot(a, dx)) / dist * T;
          if (active) {
            const PairConst& pc = mono_ ? mono_c_ : pc_[static_cast<std::size_t>(k)];
            const Real delta = P.r[ii] + P.r[jj] - dist;
            const V3 F{P.fx[i], P.fy[i], two_d ? 0.0 : P.fz[i]};
            const Real Fn = norm(F);
            if (!(Fn <= kIslandLoad * pc.jkr.F_c)) return false;
            // The member's net force moves the contact's overlap by up to F/k (k = dF/dδ here,
            // the spring that takes it up within a contact period), beside the motion.
            Real shift = 0;
            if (Fn > kIslandLoadFree * pc.jkr.F_c) {
              const Real sr =
                  contact::jkr_root_s(delta, pc.jkr, hist_[static_cast<std::size_t>(k)].a);
              const Real kn = contact::jkr_stiffness_s(sr, pc.jkr);
              if (!(kn > 0)) return false;
              shift = Fn / kn;
            }
            return delta - 2 * (nmove + move * move / dist + shift) >= lo_overlap * pc.jkr.delta_c;
          }
          // Another candidate apart: its relative motion here (form_islands() asks for the
          // bounds when the two end in different islands).
          return pair_gap(k) > 2 * move + kReachFloor * std::min(P.r[i], P.r[j]);
        };
        for (std::int64_t k = first[i]; ok && k < first[i + 1]; ++k)
          ok = test(k, static_cast<std::size_t>(nl_.pj[k]));
        for (std::int64_t q = in_first[i]; ok && q < in_first[i + 1]; ++q) {
          const std::int64_t k = in_pair[q];
          ok = test(k, static_cast<std::size_t>(nl_.pi[k]));
        }
        mr_iok_[i] = ok ? 1 : 0;
        continue;
      }
      if (!mr_cand_[i]) continue;
      bool ok = true;
      const Real d = mr_d_[i];
      // A partner that is a free candidate too: the two flights' relative motion, which in a
      // flow where neighbours move together is far below d_i + its reach (pass 2b makes sure
      // that both end free); any other partner: its reach.
      auto clear = [&](std::int64_t k, std::size_t j) {
        if (pair_fixed(k)) return true;
        const Real gap = pair_gap(k);
        if (gap > d + mr_reach_[j]) return true;
        return mr_e_[i] >= 0 && mr_e_[j] >= 0 && gap > relative_reach(i, j);
      };
      for (std::int64_t k = first[i]; ok && k < first[i + 1]; ++k)
        ok = clear(k, static_cast<std::size_t>(nl_.pj[k]));
      for (std::int64_t q = in_first[i]; ok && q < in_first[i + 1]; ++q) {
        const std::int64_t k = in_pair[q];
        ok = clear(k, static_cast<std::size_t>(nl_.pi[k]));
      }
      // 2 marks "free" (read in pass 3 only as == 2, written for i alone: no race on 1 vs 2
      // decisions of other slots, which read mr_reach_, mr_d_ and the flights only)
      if (ok) mr_cand_[i] = 2, ++n_free;
    }
    // 2b. A free particle that was cleared against a partner by their relative flights needs
    //     that partner free too: a candidate that ended busy moves by its contacts, not its
    //     flight. Such particles become busy until no decision changes (the busy set only
    //     grows; usually no round changes anything).
#pragma omp single
    {
      for (bool changed = true; changed;) {
        changed = false;
        for (std::size_t i = 0; i < n; ++i) {
          if (mr_cand_[i] != 2) continue;
          const Real d = mr_d_[i];
          auto held = [&](std::int64_t k, std::size_t j) {
            return mr_e_[j] >= 0 && mr_cand_[j] != 2 && !pair_fixed(k) &&
                   !(pair_gap(k) > d + mr_reach_[j]);
          };
          bool busy = false;
          for (std::int64_t k = first[i]; !busy && k < first[i + 1]; ++k)
            busy = held(k, static_cast<std::size_t>(nl_.pj[k]));
          for (std::int64_t q = in_first[i]; !busy && q < in_first[i + 1]; ++q) {
            const std::int64_t k = in_pair[q];
            busy = held(k, static_cast<std::size_t>(nl_.pi[k]));
          }
          if (busy) mr_cand_[i] = 1, --n_free, changed = true;
        }
      }
    }
  });
  const long n_island = islands && n_cand > 0 ? form_islands() : 0;
  if (!islands) island_first_.assign(1, 0), island_.clear();
  // Many candidates held back by their displacement since the last build: rebuild first
  // (multirate_window takes one plain step that rebuilds, then classifies again).
  // An island candidate held back so makes its whole aggregate busy (its partners are then
  // neither candidates nor anchors): one such member is enough.
  skin_limited_ = islands && (n_skin_island > 0 ||
                              static_cast<double>(n_skin) > kSkinShare * static_cast<double>(n));
  if (skin_limited_) return false;
  // A frozen particle in contact whose moving partners are all free or in islands takes no
  // sub-step (it never moves, and no busy particle needs its pairs): it joins the free list (its
  // drag bookkeeping) and, when islands exist, the window's end evaluation (the pairs it is the
  // first particle of).
  if (n_island > 0) {
    for (std::size_t i = 0; i < n; ++i) {
      if (mr_cand_[i] != 0 || !(P.flags[i] & kFrozen) || (P.flags[i] & kRemove)) continue;
      bool alone = true;
      for (std::int64_t k = first[i]; alone && k < first[i + 1]; ++k) {
        const auto j = static_cast<std::size_t>(nl_.pj[k]);
        alone = (P.flags[j] & kFrozen) || mr_cand_[j] == 2 || mr_cand_[j] == 3;
      }
      for (std::int64_t q = in_first[i]; alone && q < in_first[i + 1]; ++q) {
        const auto j = static_cast<std::size_t>(nl_.pi[in_pair[q]]);
        alone = (P.flags[j] & kFrozen) || mr_cand_[j] == 2 || mr_cand_[j] == 3;
      }
      if (alone) mr_cand_[i] = 5, ++n_free;
    }
  }
  const long n_skip = n_free + n_island;
  if (n_skip == 0 || static_cast<double>(n_skip) < kMinFreeShare * double(n)) return false;
  busy_.clear();
  free_.clear();
  eval_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t c = mr_cand_[i];
    if (c == 2 || c == 5) {
      free_.push_back(static_cast<std::int32_t>(i));
      if (c == 5) eval_.push_back(static_cast<std::int32_t>(i));
      continue;
    }
    if (c != 3) busy_.push_back(static_cast<std::int32_t>(i));
    eval_.push_back(static_cast<std::int32_t>(i));  // evaluated at the window's end
  }
  const std::size_t na = busy_.size();
  mr_allow2_.assign(na, 0);
  mr_x0_.resize(na);
  // 3. Allowance of each busy particle: the smallest gap − d_j over its free partners and the
  //    island members it is not in contact with (an active pair is a frozen particle's anchor:
  //    it does not move).
  detail::run_team(team, [&] {
#pragma omp for schedule(static)
    for (std::size_t q = 0; q < na; ++q) {
      const auto i = static_cast<std::size_t>(busy_[q]);
      Real allow = std::numeric_limits<Real>::infinity();
      for (std::int64_t k = first[i]; k < first[i + 1]; ++k) {
        const auto j = static_cast<std::size_t>(nl_.pj[k]);
        if ((mr_cand_[j] == 2 || mr_cand_[j] == 3) && !pair_fixed(k) &&
            !hist_[static_cast<std::size_t>(k)].active)
          allow = std::min(allow, pair_gap(k) - mr_d_[j]);
      }
      for (std::int64_t p = in_first[i]; p < in_first[i + 1]; ++p) {
        const std::int64_t k = in_pair[p];
        const auto j = static_cast<std::size_t>(nl_.pi[k]);
        if ((mr_cand_[j] == 2 || mr_cand_[j] == 3) && !pair_fixed(k) &&
            !hist_[static_cast<std::size_t>(k)].active)
          allow = std::min(allow, pair_gap(k) - mr_d_[j]);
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
  bool ok = classify_window(static_cast<Real>(L) * dt);
  // With islands, a window that many particles spend busy (an impact on a large island makes
  // all of it busy for the few contact periods the new contact needs) or that declines is tried
  // again an eighth as long: the island is back after the contact has settled, not after the
  // whole window.
  // The shorter length holds for the next windows of this loop step and doubles after each
  // window that was not busy, back to the whole loop step.
  const bool heavy =
      ok ? static_cast<double>(busy_.size()) > kBusyShare * static_cast<double>(p_.size())
         : !skin_limited_;
  if (islands_usable() && L >= 64 && heavy) {
    L = std::max<long>(2, L / 8);
    mr_cap_ = L;
    ok = classify_window(static_cast<Real>(L) * dt);
  } else if (!heavy && mr_cap_ < std::numeric_limits<long>::max() / 2) {
    mr_cap_ *= 2;
  }
  times_.multirate += seconds(t0, Clock::now());
  if (!ok && skin_limited_) {
    skin_limited_ = false;
    need_rebuild_ = true;
    step();
    return 1;
  }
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
      // Islands: one implicit step to Ts, their velocity half a sub-step earlier (their forces
      // are evaluated below, with the busy ones').
      solve_islands(Ts, maxf);
      int leave_free = remove_x ? mark_outside_x(free_.data(), free_.size()) : 0;
      if (remove_x && !island_.empty())
        leave_free |= mark_outside_x(island_.data(), island_.size());
      const auto t3 = Clock::now();
      times_.multirate += seconds(t2, t3);
      mr_.busy += static_cast<double>(s) * static_cast<double>(na);
      mr_.free += static_cast<double>(s) * static_cast<double>(free_.size());
      mr_.island += static_cast<double>(s) * static_cast<double>(island_.size());
      if (clean) {
        // (The classification keeps every free flight inside the skin and the open ends; were
        // it not so by rounding, the next step's checks rebuild.)
        if (leave_free || maxf > lim2) need_rebuild_ = true;
        froze_flag_ = 0;
        probe_hit_flag_ = 0;
        const std::int32_t* ev = island_.empty() ? act : eval_.data();
        const std::size_t ne = island_.empty() ? na : eval_.size();
        detail::run_team(ne >= kStepParallelMin ? team_.size : 1,
                         [&] { force_team(true, ev, ne); });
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
