#include "lbdem/dem/dem_solver.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <string>

#include "lbdem/analysis/kernels/union_find.hpp"
#include "lbdem/dem/drag_kick.hpp"
#include "team.hpp"

namespace lbdem::dem {

namespace {

template <bool... Bs>
struct BoolPack {};
template <class F, bool... Bs>
void dispatch(F&& f, BoolPack<Bs...> p) {
  f(p);
}
template <class F, bool... Bs, class... R>
void dispatch(F&& f, BoolPack<Bs...>, bool b, R... r) {
  if (b)
    dispatch(f, BoolPack<Bs..., true>{}, r...);
  else
    dispatch(f, BoolPack<Bs..., false>{}, r...);
}

using detail::Clock;
using detail::seconds;

inline std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b));
  const auto hi = static_cast<std::uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

}  // namespace

DemSolver::DemSolver(DemConfig cfg) : cfg_(std::move(cfg)) {
  // LBDEM_DEM_TEAM=all: always the full team (thread-scaling measurements); =one: always one
  // thread (what the DEM did below 4096 particles before the one-team step: the "before" runs
  // of docs/performance.md).
  if (const char* e = std::getenv("LBDEM_DEM_TEAM")) {
    team_.adaptive = std::string(e) != "all" && std::string(e) != "one";
    team_.one = std::string(e) == "one";
  }
  p_.n_walls = static_cast<int>(cfg_.walls.size());
  Real dc = 0;
  if (cfg_.choice.jkr && cfg_.max_radius > 0)
    dc = contact::jkr_constants(0.5 * cfg_.max_radius, cfg_.pair.E, cfg_.pair.gamma).delta_c;
  extra_ = std::fabs(cfg_.pair.break_ratio) * dc * (1 + 1e-9) + cfg_.skin;
  nl_.configure(cfg_.dimension, cfg_.lo, cfg_.hi, cfg_.periodic, 2 * cfg_.max_radius + extra_);
}

void DemSolver::initialize() {
  rebuild();
  compute_forces(false);
  initialized_ = true;
}

void DemSolver::step() {
  // One team per step (issue 8): the first half kick and the drift, then — unless this step
  // rebuilds the neighbour list or must call the force hook — the pair sweep and the gather +
  // wall sweep + second half kick, all as static `omp for` inside one `omp parallel`. Barriers
  // only where the data flow needs them: after the drift (largest displacement, the partners'
  // positions) and after the pair sweep (pf_). Any thread count gives the same bits: every loop
  // writes per-particle or per-pair slots only, and the one reduction (max) is exact.
  if (!initialized_) initialize();
  const auto t0 = Clock::now();
  const Real dt = cfg_.dt;
  const std::size_t n = p_.size();
  const Real lim2 = 0.25 * cfg_.skin * cfg_.skin;
  // Particles inserted since the last rebuild: room for their packed positions, and a rebuild
  // before the force evaluation (the neighbour list does not know them yet).
  if (posr_.size() < n) posr_.resize(n);
  if (nl_.first.size() != n + 1) need_rebuild_ = true;
  const bool drag = drag_on_;
  if (drag) ensure_drag_storage(n);
  if (kick_c_.size() < n) kick_c_.resize(n);
  // The hook's last arrays stay valid for this step unless a rebuild reorders the slots (its
  // predicates depend on the slot order and the fluid step, not on x or v): a step that
  // rebuilds asks it again in compute_forces.
  const bool hook_call = hook_call_needed();
  const bool remove_x = cfg_.remove_outside_x;
  Real maxd2 = 0;
  int leave = 0;
  bool split = false;
  froze_flag_ = 0;
  probe_hit_flag_ = 0;
  Clock::time_point t1 = t0;
  const int team = pick_team(n);
  detail::run_team(team, [&] {
    if (drag)
      first_kick_drag(maxd2, nullptr, n);  // ends with the barrier of its reduction
    else
      kick_drift(maxd2, nullptr, n);
    if (remove_x) {
#pragma omp single
      leave = mark_outside_x(nullptr, n);
    }
    // Every thread takes the same decision from the same shared values.
    const bool s = hook_call || need_rebuild_ || leave || maxd2 > lim2;
#pragma omp master
    {
      split = s;
      times_.team = omp_get_num_threads();
      t1 = Clock::now();
    }
    if (!s) force_team(true, nullptr, n);
  });
  time_ += dt;
  ++steps_;
  times_.integrate += seconds(t0, t1);
  if (!split)
    kick_nc_ = drag ? n : 0, kick_gen_ = drag_gen_;  // this step's second kick filled kick_c_
  if (split) {
    if (need_rebuild_ || leave || maxd2 > lim2) {
      rebuild();
      times_.neighbors += seconds(t1, Clock::now());
    }
    compute_forces(true);
  } else {
    if (froze_flag_) need_rebuild_ = true;
    wall_probe_active_ = probe_hit_flag_ != 0;
    times_.contacts += seconds(t1, Clock::now());
  }
  ++times_.steps;
  record_team(seconds(t0, Clock::now()));
}

namespace {
constexpr int kTeamWindow = 64;                           // steps per measured window
constexpr long kTeamProbe = 2048, kTeamProbeMax = 65536;  // steps between probes of the other team
}  // namespace

int DemSolver::pick_team(std::size_t n) {
  // Windows of kTeamWindow steps: one thread first, then the full team, then the faster of the
  // two, with a window of the slower one (a probe) every probe_every steps: doubled, up to
  // kTeamProbeMax, each time the probe loses by more than 2×, and back to kTeamProbe when it
  // wins. A window that is clearly losing ends early (record_team), so a team that a loaded
  // machine makes ten times slower costs a few steps, not a window.
  TeamChoice& c = team_;
  const int all = omp_get_max_threads();
  if (n < kStepParallelMin || all == 1 || c.one) return c.size = 1;
  if (!c.adaptive) return c.size = all;
  if (c.window != 1 && c.window != all) {  // first call, or the thread count changed
    c.per_step[0] = c.per_step[1] = -1;
    c.next_probe = c.probe_every = 0;
    c.window = all, c.left = 0;
  }
  if (c.left == 0) {
    const bool have1 = c.per_step[0] >= 0, haveT = c.per_step[1] >= 0;
    c.probe = false;
    if (!have1) {
      c.window = 1;
    } else if (!haveT) {
      c.window = all;
    } else {
      const int faster = c.per_step[0] < c.per_step[1] ? 1 : all;
      c.probe = steps_ >= c.next_probe;
      c.window = c.probe ? (faster == 1 ? all : 1) : faster;
    }
    c.left = kTeamWindow;
    c.acc = 0;
  }
  return c.size = c.window;
}

void DemSolver::record_team(double step_s) {
  TeamChoice& c = team_;
  if (!c.adaptive || c.left == 0 || c.size != c.window) return;
  c.acc += step_s;
  --c.left;
  const int k = c.window == 1 ? 0 : 1;
  const double other = c.per_step[1 - k];
  const int done = kTeamWindow - c.left;
  // Lost already: slower than the other team's whole window, or 4× slower after 4 steps.
  const bool lost =
      other >= 0 && (c.acc > other * kTeamWindow || (done >= 4 && c.acc > 4 * other * done));
  if (c.left > 0 && !lost) return;
  c.left = 0;
  const double mean = c.acc / done;
  c.per_step[k] = mean;
  if (other < 0) return;  // the other team not measured yet
  if (c.probe_every == 0) c.probe_every = kTeamProbe;
  if (mean > 2 * other)
    c.probe_every = std::min(2 * c.probe_every, kTeamProbeMax);  // a clear loser: look less
  else if (c.probe && mean < other)
    c.probe_every = kTeamProbe;  // the probe won: it is the faster team from now on
  if (c.probe || c.next_probe == 0) c.next_probe = steps_ + c.probe_every;
}

bool DemSolver::hook_call_needed() const {
  const std::size_t n = p_.size();
  if (!external_) return false;
  if (!(ext_[0].size() == n && external_->add_unchanged(p_))) return true;
  return external_->has_drag() && !(drag_[0].size() == n && external_->drag_unchanged(p_));
}

int DemSolver::mark_outside_x(const std::int32_t* act, std::size_t na) {
  int leave = 0;
  ParticleStore& P = p_;
  const Real xlo = cfg_.lo[0], xhi = cfg_.hi[0];
  for (std::size_t q = 0; q < na; ++q)
    if (const std::size_t i = act ? static_cast<std::size_t>(act[q]) : q;
        P.x[i] > xhi || P.x[i] < xlo) {
      P.flags[i] = static_cast<std::uint8_t>(P.flags[i] | kRemove);
      leave = 1;
    }
  return leave;
}

void DemSolver::kick_drift(Real& maxd2, const std::int32_t* act, std::size_t na) {
  // Called by every thread of the step's team (orphaned `omp for`).
  const Real dt = cfg_.dt, half = 0.5 * dt;
  ParticleStore& P = p_;
  // Raw restrict pointers: lets the compiler keep them in registers and vectorise (perf showed
  // the vector data pointers reloaded every iteration).
  Real* __restrict x = P.x.data();
  Real* __restrict y = P.y.data();
  Real* __restrict z = P.z.data();
  Real* __restrict vx = P.vx.data();
  Real* __restrict vy = P.vy.data();
  Real* __restrict vz = P.vz.data();
  Real* __restrict wx = P.wx.data();
  Real* __restrict wy = P.wy.data();
  Real* __restrict wz = P.wz.data();
  Real* __restrict v0x = P.v0x.data();
  Real* __restrict v0y = P.v0y.data();
  Real* __restrict v0z = P.v0z.data();
  const Real* __restrict fx = P.fx.data();
  const Real* __restrict fy = P.fy.data();
  const Real* __restrict fz = P.fz.data();
  const Real* __restrict tx = P.tx.data();
  const Real* __restrict ty = P.ty.data();
  const Real* __restrict tz = P.tz.data();
  const Real* __restrict im = P.inv_m.data();
  const Real* __restrict iI = P.inv_I.data();
  const Real* __restrict xb = P.xb.data();
  const Real* __restrict yb = P.yb.data();
  const Real* __restrict zb = P.zb.data();
  const std::uint8_t* __restrict fl = P.flags.data();
  const Real* __restrict rr = P.r.data();
  PosR* __restrict pr = posr_.data();
  // First half kick + drift (physics.md §4.2). Frozen particles have v = ω = 0 and driven ones
  // keep their velocity: the kick is multiplied by 0 for both (branch-free). In 2D, F_z and
  // T_x, T_y are zero (particle_sweep), so v_z = ω_x = ω_y = 0 stay exact.
  // One body, two loops: the contiguous one (act == nullptr, every step of the single-rate
  // solver) without the index indirection, so that the compiler vectorises it; the same
  // arithmetic per particle either way. The reduction variable is passed in (each thread's
  // private copy, not the captured shared one).
  const auto body = [&](std::size_t i, Real & m2) __attribute__((always_inline)) {
    const Real mk = (fl[i] & (kFrozen | kDriven)) ? 0.0 : 1.0;
    const Real hm = mk * (half * im[i]), hI = mk * (half * iI[i]);
    v0x[i] = vx[i], v0y[i] = vy[i], v0z[i] = vz[i];
    vx[i] += hm * fx[i];
    vy[i] += hm * fy[i];
    vz[i] += hm * fz[i];
    wx[i] += hI * tx[i];
    wy[i] += hI * ty[i];
    wz[i] += hI * tz[i];
    x[i] += dt * vx[i];
    y[i] += dt * vy[i];
    z[i] += dt * vz[i];
    const Real dx = x[i] - xb[i], dy = y[i] - yb[i], dz = z[i] - zb[i];
    m2 = std::max(m2, dx * dx + dy * dy + dz * dz);
    pr[i] = PosR{x[i], y[i], z[i], rr[i]};
  };
  if (act) {
#pragma omp for schedule(static) reduction(max : maxd2)
    for (std::size_t q = 0; q < na; ++q) body(static_cast<std::size_t>(act[q]), maxd2);
  } else {
#pragma omp for simd schedule(static) reduction(max : maxd2)
    for (std::size_t i = 0; i < na; ++i) body(i, maxd2);
  }
}

void DemSolver::first_kick_drag(Real& maxd2, const std::int32_t* act, std::size_t na) {
  // First half kick with the drag of the last evaluation (K, u in drag_), integrated exactly
  // (drag_kick.hpp), then the same drift as the plain loop. Moving particles accumulate the exact
  // ODE impulse m (v' − v) − F h; frozen and driven ones are not kicked but still exchange
  // momentum with the fluid: J += K (u − v) h. In 2D there is no drag along z (v_z stays 0).
  // Called by every thread of the step's team (orphaned `omp for`); step() sized the arrays.
  const std::size_t n = p_.size();
  const Real dt = cfg_.dt, half = 0.5 * dt;
  const bool three_d = cfg_.dimension != 2;
  ParticleStore& P = p_;
  Real* __restrict x = P.x.data();
  Real* __restrict y = P.y.data();
  Real* __restrict z = P.z.data();
  Real* __restrict vx = P.vx.data();
  Real* __restrict vy = P.vy.data();
  Real* __restrict vz = P.vz.data();
  Real* __restrict wx = P.wx.data();
  Real* __restrict wy = P.wy.data();
  Real* __restrict wz = P.wz.data();
  Real* __restrict vnx = P.v0x.data();
  Real* __restrict vny = P.v0y.data();
  Real* __restrict vnz = P.v0z.data();
  const Real* __restrict fx = P.fx.data();
  const Real* __restrict fy = P.fy.data();
  const Real* __restrict fz = P.fz.data();
  const Real* __restrict tx = P.tx.data();
  const Real* __restrict ty = P.ty.data();
  const Real* __restrict tz = P.tz.data();
  const Real* __restrict ms = P.m.data();
  const Real* __restrict im = P.inv_m.data();
  const Real* __restrict iI = P.inv_I.data();
  const Real* __restrict xb = P.xb.data();
  const Real* __restrict yb = P.yb.data();
  const Real* __restrict zb = P.zb.data();
  const std::uint8_t* __restrict fl = P.flags.data();
  const Real* __restrict rr = P.r.data();
  const Real* __restrict K = drag_[0].data();
  const Real* __restrict ux = drag_[1].data();
  const Real* __restrict uy = drag_[2].data();
  const Real* __restrict uz = drag_[3].data();
  Real* __restrict jx = P.jx.data();
  Real* __restrict jy = P.jy.data();
  Real* __restrict jz = P.jz.data();
  Real* __restrict kdt = P.kdt.data();
  PosR* __restrict pr = posr_.data();
  // ext_ holds the last evaluation's hook forces (aligned with the slots: a rebuild comes later);
  // particles inserted since (appended: slots ≥ n_ext) had no hook force yet
  const std::size_t n_ext = std::min(ext_[0].size(), n);
  const std::size_t nc = std::min(kick_nc_, n);
  const Real* __restrict kc = kick_c_.data();
  const Real* __restrict ex0 = ext_[0].data();
  const Real* __restrict ex1 = ext_[1].data();
  const Real* __restrict ex2 = ext_[2].data();
#pragma omp for schedule(static) reduction(max : maxd2)
  for (std::size_t q = 0; q < na; ++q) {
    const std::size_t i = act ? static_cast<std::size_t>(act[q]) : q;
    // Frozen and driven: the kick is multiplied by 0 (c = 0), as in the plain loop.
    const bool fixed = fl[i] & (kFrozen | kDriven);
    const Real mk = fixed ? 0.0 : 1.0;
    const Real k = K[i], kh = k * half;
    const Real hm = mk * (half * im[i]), hI = mk * (half * iI[i]);
    const Real c = fixed ? 0.0 : i < nc ? kc[i] : drag_kick_factor(k, hm);
    const Real v0x = vx[i], v0y = vy[i], v0z = vz[i];
    vnx[i] = v0x, vny[i] = v0y, vnz[i] = v0z;
    vx[i] = drag_kick(v0x, fx[i], k, ux[i], c);
    vy[i] = drag_kick(v0y, fy[i], k, uy[i], c);
    vz[i] = three_d ? drag_kick(v0z, fz[i], k, uz[i], c) : v0z + c * fz[i];  // 2D: F_z = 0
    wx[i] += hI * tx[i];
    wy[i] += hI * ty[i];
    wz[i] += hI * tz[i];
    if (k != 0) {
      if (fixed) {
        jx[i] += kh * (ux[i] - v0x);
        jy[i] += kh * (uy[i] - v0y);
        if (three_d) jz[i] += kh * (uz[i] - v0z);
      } else {
        const Real m = ms[i];
        jx[i] += drag_kick_impulse(m, v0x, vx[i], fx[i], half);
        jy[i] += drag_kick_impulse(m, v0y, vy[i], fy[i], half);
        if (three_d) jz[i] += drag_kick_impulse(m, v0z, vz[i], fz[i], half);
      }
      kdt[i] += kh;
    }
    if (i < n_ext) {  // the hook's other forces (the coupling's resolved stress): their impulse
      jx[i] += half * ex0[i];
      jy[i] += half * ex1[i];
      if (three_d) jz[i] += half * ex2[i];
    }
    x[i] += dt * vx[i];
    y[i] += dt * vy[i];
    z[i] += dt * vz[i];
    const Real dx = x[i] - xb[i], dy = y[i] - yb[i], dz = z[i] - zb[i];
    maxd2 = std::max(maxd2, dx * dx + dy * dy + dz * dz);
    pr[i] = PosR{x[i], y[i], z[i], rr[i]};
  }
}

void DemSolver::ensure_drag_storage(std::size_t n) {
  // Particles inserted since the last evaluation have no drag yet (K = 0: plain first kick) and
  // start their accumulators at zero; existing slots keep their values.
  for (auto& d : drag_)
    if (d.size() < n) d.resize(n, 0.0);
  if (!p_.drag_accumulators) p_.set_drag_accumulators(true);
  for (auto* a : {&p_.jx, &p_.jy, &p_.jz, &p_.kdt})
    if (a->size() != n) a->resize(n, 0.0);
}

void DemSolver::set_external_force(std::shared_ptr<ExternalForce> f) {
  external_ = std::move(f);
  const bool d = external_ && external_->has_drag();
  if (d != p_.drag_accumulators) p_.set_drag_accumulators(d);
  if (!d) {
    drag_on_ = false;
    for (auto& a : drag_) {
      a.clear();
      a.shrink_to_fit();
    }
  }
}

void DemSolver::pack_all() {
  const std::size_t n = p_.size();
  posr_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    posr_[i] = PosR{p_.x[i], p_.y[i], p_.z[i], p_.r[i]};
  }
}

void DemSolver::rebuild() {
  kick_nc_ = 0;  // slots are about to change
  const std::size_t n0 = p_.size();
  for (int a = 0; a < cfg_.dimension; ++a) {
    if (!cfg_.periodic[a]) continue;
    std::vector<Real>& c = a == 0 ? p_.x : a == 1 ? p_.y : p_.z;
    const Real lo = cfg_.lo[a], hi = cfg_.hi[a], L = hi - lo;
    for (std::size_t i = 0; i < n0; ++i) {
      while (c[i] < lo) c[i] += L;
      while (c[i] >= hi) c[i] -= L;
    }
  }
  for (std::size_t i = 0; i < n0; ++i) removed_ += (p_.flags[i] & kRemove) ? 1 : 0;
  nl_.sort_order(p_, perm_);
  p_.permute(perm_);
  nl_.build(p_, extra_);
  ++rebuilds_;

  // Carry the history of active contacts over by key (min id, max id), physics.md §4.9.
  old_keys_.clear();
  for (std::size_t k = 0; k < hist_.size(); ++k)
    if (hist_[k].active) old_keys_.emplace_back(key_[k], static_cast<std::int64_t>(k));
  std::sort(old_keys_.begin(), old_keys_.end());
  std::vector<ContactHistory> old_hist;
  old_hist.swap(hist_);
  std::vector<std::uint8_t> old_first;
  old_first.swap(first_min_);

  const std::size_t np = nl_.pi.size();
  // Monodisperse and no fixed particles: every pair has the same constants (no per-pair table:
  // 48 bytes per pair less to stream through the pair sweep).
  mono_ = p_.size() > 0 && !cfg_.choice.rolling && !cfg_.choice.twisting;
  for (std::size_t i = 0; i < p_.size() && mono_; ++i)
    mono_ = p_.r[i] == p_.r[0] && p_.flags[i] == 0;
  if (mono_) {
    const Real r = p_.r[0];
    mono_c_.R = 0.5 * r;
    mono_c_.m = 0.5 * p_.m[0];
    mono_c_.jkr = cfg_.choice.jkr ? contact::jkr_constants(mono_c_.R, cfg_.pair.E, cfg_.pair.gamma)
                                  : contact::JkrConstants{};
    mono_c_.r_break = 2 * r + std::fabs(cfg_.pair.break_ratio) * mono_c_.jkr.delta_c;
  }
  pc_.resize(mono_ ? 0 : np);
  hist_.assign(np, ContactHistory{});
  key_.resize(np);
  first_min_.resize(np);
  pf_.resize(np);
  touch_.assign(np, 0);
  const bool jkr = cfg_.choice.jkr;
  const Real brk = std::fabs(cfg_.pair.break_ratio);
#pragma omp parallel if (np >= kParallelMin)
  {
    Real last_R = -1;
    contact::JkrConstants last{};
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < np; ++k) {
      const auto i = static_cast<std::size_t>(nl_.pi[k]), j = static_cast<std::size_t>(nl_.pj[k]);
      const std::int64_t a = p_.id[i], b = p_.id[j];
      key_[k] = pair_key(a, b);
      first_min_[k] = a < b;
      if (!mono_) {
        PairConst& c = pc_[k];
        const Real ri = p_.r[i], rj = p_.r[j];
        c.R = ri * rj / (ri + rj);
        // m*: a frozen or driven partner has infinite mass (physics.md §4.6); two frozen
        // particles never interact (m* = 0 marks the pair as skipped).
        const bool fi = p_.flags[i] & (kFrozen | kDriven), fj = p_.flags[j] & (kFrozen | kDriven);
        const bool zi = p_.flags[i] & kFrozen, zj = p_.flags[j] & kFrozen;
        c.m = (zi && zj)    ? 0.0
              : (fi && !fj) ? p_.m[j]
              : (fj && !fi) ? p_.m[i]
                            : p_.m[i] * p_.m[j] / (p_.m[i] + p_.m[j]);
        if (jkr) {
          if (c.R != last_R)
            last = contact::jkr_constants(c.R, cfg_.pair.E, cfg_.pair.gamma), last_R = c.R;
          c.jkr = last;
          c.r_break = ri + rj + brk * last.delta_c;
        } else {
          c.jkr = {};
          c.r_break = ri + rj;
        }
      }
      auto it = std::lower_bound(old_keys_.begin(), old_keys_.end(),
                                 std::make_pair(key_[k], std::int64_t{-1}));
      if (it != old_keys_.end() && it->first == key_[k]) {
        ContactHistory h = old_hist[static_cast<std::size_t>(it->second)];
        if (old_first[static_cast<std::size_t>(it->second)] != first_min_[k])
          for (Real& s : h.xs) s = -s;  // ξ_s is odd under i↔j; ξ_R, ξ_T, a are even
        hist_[k] = h;
      }
    }
  }
  const std::size_t n = p_.size();
  pack_all();
  std::copy(p_.x.begin(), p_.x.end(), p_.xb.begin());
  std::copy(p_.y.begin(), p_.y.end(), p_.yb.begin());
  std::copy(p_.z.begin(), p_.z.end(), p_.zb.begin());
  (void)n;
  need_rebuild_ = false;
}

template <class S, bool kMono>
void DemSolver::pair_sweep(const std::int32_t* act, std::size_t na) {
  // Over first particles i (their pairs are contiguous): the force on i is summed here in pair
  // order and stored in fx..tz; pf_[k] keeps only what the second particle j needs (F on i,
  // and n × F_t or T_j), gathered in particle_sweep. Same summation order as a separate gather.
  const Real dt = cfg_.dt;
  ParticleStore& P = p_;
  contact::ContactMaterial mat = cfg_.pair;
  // Events are located in steps only: the first evaluation (initialize) has no step behind it.
  mat.locate = mat.locate && initialized_;
  mat.predict = mat.predict && initialized_ && S::kDamp;  // v^n exists once a step has run
  const Real* __restrict V0X = P.v0x.data();
  const Real* __restrict V0Y = P.v0y.data();
  const Real* __restrict V0Z = P.v0z.data();
  const std::int64_t* __restrict first = nl_.first.data();
  const std::int32_t* __restrict pj = nl_.pj.data();
  const std::uint8_t* __restrict code = nl_.shift_code.data();
  const PairConst* __restrict pc = pc_.data();
  ContactHistory* __restrict hist = hist_.data();
  PairForce* __restrict pf = pf_.data();
  std::uint8_t* __restrict touch = touch_.data();
  const PosR* __restrict PR = posr_.data();
  const Real* __restrict VX = P.vx.data();
  const Real* __restrict VY = P.vy.data();
  const Real* __restrict VZ = P.vz.data();
  const Real* __restrict WX = P.wx.data();
  const Real* __restrict WY = P.wy.data();
  const Real* __restrict WZ = P.wz.data();
  // Orphaned, in the team of step() or compute_forces; its barrier orders it before the gather.
#pragma omp for schedule(static)
  for (std::size_t q = 0; q < na; ++q) {
    const std::size_t i = act ? static_cast<std::size_t>(act[q]) : q;
    if (first[i] == first[i + 1]) continue;  // no pairs: particle_sweep starts from zero
    V3 Fo{}, To{};
    const PosR pi_ = PR[i];
    const Real xi = pi_.x, yi = pi_.y, zi = pi_.z, ri = pi_.r;
    for (std::int64_t k = first[i]; k < first[i + 1]; ++k) {
      const PairConst& c = kMono ? mono_c_ : pc[k];
      ContactHistory& h = hist[k];
      const auto j = static_cast<std::size_t>(pj[k]);
      const V3 s = nl_.shift[code[k]];
      const PosR pj_ = PR[j];
      const V3 d{pj_.x + s.x - xi, pj_.y + s.y - yi, pj_.z + s.z - zi};
      const Real r2 = dot(d, d);
      const Real rj = pj_.r, rsum = ri + rj;
      // Cheap rejection before any sqrt/JKR work; non-touching pairs only clear their flag.
      if (c.m == 0 || (!h.active && r2 >= rsum * rsum)) {
        touch[k] = 0;
        continue;
      }
      if (h.active && r2 >= c.r_break * c.r_break && !mat.locate) {
        h = ContactHistory{};
        touch[k] = 0;
        continue;
      }
      const Real dist = std::sqrt(r2);
      contact::ContactGeom g;
      g.n = (1.0 / dist) * d;
      g.delta = rsum - dist;
      const V3 wi{WX[i], WY[i], WZ[i]}, wj{WX[j], WY[j], WZ[j]};
      g.v_rel = V3{VX[i] - VX[j], VY[i] - VY[j], VZ[i] - VZ[j]} + cross(ri * wi + rj * wj, g.n);
      g.w_rel = wi - wj;
      g.R = c.R;
      g.m = c.m;
      g.r_i = ri;
      g.r_j = rj;
      g.jkr = c.jkr;
      if (mat.predict) {
        g.v_damp =
            dot(V3{2 * VX[i] - V0X[i] - 2 * VX[j] + V0X[j], 2 * VY[i] - V0Y[i] - 2 * VY[j] + V0Y[j],
                   2 * VZ[i] - V0Z[i] - 2 * VZ[j] + V0Z[j]},
                g.n);
      }
      contact::ContactOut o;
      if (contact::evaluate_contact<S>(g, mat, h, dt, o)) {
        Fo += o.F_i;
        if constexpr (S::kRoll || S::kTwist) {
          To += o.T_i;
          pf[k] = PairForce{o.F_i, o.T_j};
        } else {
          To += o.nxF;
          pf[k] = PairForce{o.F_i, o.nxF};
        }
        touch[k] = 1;
      } else {
        touch[k] = 0;
      }
    }
    P.fx[i] = Fo.x, P.fy[i] = Fo.y, P.fz[i] = Fo.z;
    P.tx[i] = To.x, P.ty[i] = To.y, P.tz[i] = To.z;
  }
}

template <class SW, bool kWalls>
void DemSolver::particle_sweep(bool kick, const std::int32_t* act, std::size_t na) {
  const Real dt = cfg_.dt, half = 0.5 * dt;
  ParticleStore& P = p_;
  const bool ext = external_ != nullptr, two_d = cfg_.dimension == 2;
  const bool freeze = cfg_.freeze_walls;
  const V3 g = cfg_.gravity;
  const bool gravity = g.x != 0 || g.y != 0 || g.z != 0;
  const int nw = P.n_walls;
  contact::ContactMaterial wm = cfg_.wall;
  wm.locate = wm.locate && initialized_;
  wm.predict = wm.predict && initialized_ && SW::kDamp;
  const PairForce* __restrict pf = pf_.data();
  const std::uint8_t* __restrict touch = touch_.data();
  const bool extra = cfg_.choice.rolling || cfg_.choice.twisting;
  const std::int64_t* __restrict first = nl_.first.data();
  const std::int64_t* __restrict in_first = nl_.in_first.data();
  const std::int32_t* __restrict in_pair = nl_.in_pair.data();
  // Drag of this evaluation (one flag for the whole sweep; without it the kick below is the
  // plain velocity Verlet kick, arithmetic unchanged).
  const bool drag = drag_on_;
  const Real* __restrict dK = drag_[0].data();
  const Real* __restrict dux = drag_[1].data();
  const Real* __restrict duy = drag_[2].data();
  const Real* __restrict duz = drag_[3].data();
  const std::size_t nc = kick_gen_ == drag_gen_ ? std::min(kick_nc_, P.size()) : 0;
  DragFactorMemo memo;  // after a drag refill, per thread: one factor for particles alike
  // Orphaned, in the team of step() or compute_forces; nowait: the team ends right after.
#pragma omp for schedule(static) nowait
  for (std::size_t q = 0; q < na; ++q) {
    const std::size_t i = act ? static_cast<std::size_t>(act[q]) : q;
    // Fixed-order gather (physics.md §4.9): the pairs where i is first were summed by
    // pair_sweep (in fx..tz); subtract those where it is second, in CSR order.
    V3 F{}, T{};
    if (first[i] < first[i + 1]) F = {P.fx[i], P.fy[i], P.fz[i]}, T = {P.tx[i], P.ty[i], P.tz[i]};
    for (std::int64_t q = in_first[i]; q < in_first[i + 1]; ++q) {
      const std::int32_t k = in_pair[q];
      if (!touch[k]) continue;
      F -= pf[k].F;
      T += pf[k].T;  // T_j, or n × F_t (same sign for both partners)
    }
    if (!extra) T = P.r[i] * T;
    std::uint8_t f = P.flags[i];
    if constexpr (kWalls) {
      if (!(f & kFrozen)) {
        const V3 x{P.x[i], P.y[i], P.z[i]};
        const Real r = P.r[i];
        for (int w = 0; w < nw; ++w) {
          const WallContactGeom wg = wall_geometry(cfg_.walls[static_cast<std::size_t>(w)], x, r);
          ContactHistory& h =
              P.wall_hist[i * static_cast<std::size_t>(nw) + static_cast<std::size_t>(w)];
          if (!h.active && wg.delta < 0) continue;
          if (freeze && wg.delta >= 0 && !(f & kDriven)) {
            f = static_cast<std::uint8_t>(f | kFrozen);
            P.flags[i] = f;
            P.vx[i] = P.vy[i] = P.vz[i] = 0;
            P.wx[i] = P.wy[i] = P.wz[i] = 0;
#pragma omp atomic write
            froze_flag_ = 1;
            break;
          }
          contact::ContactGeom cg;
          cg.n = wg.n;
          cg.delta = wg.delta;
          const V3 wi{P.wx[i], P.wy[i], P.wz[i]};
          cg.v_rel = V3{P.vx[i], P.vy[i], P.vz[i]} + cross(r * wi, wg.n);
          cg.w_rel = wi;
          cg.R = wg.R_eff;
          cg.m = P.m[i];
          cg.r_i = r;
          cg.r_j = 0;
          if constexpr (SW::kJkr) cg.jkr = contact::jkr_constants(wg.R_eff, wm.E, wm.gamma);
          if (wm.predict) {
            cg.v_damp = dot(
                V3{2 * P.vx[i] - P.v0x[i], 2 * P.vy[i] - P.v0y[i], 2 * P.vz[i] - P.v0z[i]}, wg.n);
          }
          contact::ContactOut o;
          if (contact::evaluate_contact<SW>(cg, wm, h, dt, o)) {
            F += o.F_i;
            T += o.T_i;
            if (P.id[i] == probe_id_ && w == probe_wall_) {
              wall_probe_out_ = o;  // one particle: a single writer
#pragma omp atomic write
              probe_hit_flag_ = 1;
            }
          }
        }
      }
    }
    if (gravity) {
      const Real m = P.m[i];
      F += V3{m * g.x, m * g.y, m * g.z};
    }
    if (ext) {
      F += V3{ext_[0][i], ext_[1][i], ext_[2][i]};
      T += V3{ext_[3][i], ext_[4][i], ext_[5][i]};
    }
    if (two_d) F.z = 0, T.x = 0, T.y = 0;
    P.fx[i] = F.x, P.fy[i] = F.y, P.fz[i] = F.z;
    P.tx[i] = T.x, P.ty[i] = T.y, P.tz[i] = T.z;
    if (kick && drag) {
      // Second half kick with this evaluation's drag, exact (drag_kick.hpp); same bookkeeping
      // as the first kick (first_kick_drag). 2D: no drag along z, v_z stays 0.
      const Real k = dK[i], kh = k * half;
      P.jx[i] += half * ext_[0][i];  // the hook's other forces: their impulse (second half kick)
      P.jy[i] += half * ext_[1][i];
      if (!two_d) P.jz[i] += half * ext_[2][i];
      if (f & (kFrozen | kDriven)) {
        if (k != 0) {
          P.jx[i] += kh * (dux[i] - P.vx[i]);
          P.jy[i] += kh * (duy[i] - P.vy[i]);
          if (!two_d) P.jz[i] += kh * (duz[i] - P.vz[i]);
          P.kdt[i] += kh;
        }
      } else {
        const Real hm = half * P.inv_m[i], hI = half * P.inv_I[i];
        // K, h and m as when kick_c_ was filled (no drag refill since): the same c, no expm1
        const Real c = i < nc ? kick_c_[i] : memo.kick(k, hm);
        kick_c_[i] = c;
        const V3 v0{P.vx[i], P.vy[i], P.vz[i]};
        const V3 v1{drag_kick(v0.x, F.x, k, dux[i], c), drag_kick(v0.y, F.y, k, duy[i], c),
                    two_d ? v0.z + c * F.z : drag_kick(v0.z, F.z, k, duz[i], c)};
        P.vx[i] = v1.x, P.vy[i] = v1.y, P.vz[i] = v1.z;
        P.wx[i] += hI * T.x, P.wy[i] += hI * T.y, P.wz[i] += hI * T.z;
        if (k != 0) {
          const Real m = P.m[i];
          P.jx[i] += drag_kick_impulse(m, v0.x, v1.x, F.x, half);
          P.jy[i] += drag_kick_impulse(m, v0.y, v1.y, F.y, half);
          if (!two_d) P.jz[i] += drag_kick_impulse(m, v0.z, v1.z, F.z, half);
          P.kdt[i] += kh;
        }
      }
    } else if (kick && !(f & (kFrozen | kDriven))) {
      const Real hm = half * P.inv_m[i], hI = half * P.inv_I[i];
      P.vx[i] += hm * F.x, P.vy[i] += hm * F.y, P.vz[i] += hm * F.z;
      P.wx[i] += hI * T.x, P.wy[i] += hI * T.y, P.wz[i] += hI * T.z;
    }
  }
}

void DemSolver::compute_forces(bool kick) {
  const auto t0 = Clock::now();
  const std::size_t n = p_.size();
  // The hook's arrays are kept when it says the values are those of its last call for the
  // same slots (a rebuild in this step reorders them: the hook sees it in the store).
  if (external_ && !(ext_[0].size() == n && external_->add_unchanged(p_))) {
    for (auto& e : ext_) e.assign(n, 0.0);
    external_->add(p_, time_,
                   ForceArrays{ext_[0].data(), ext_[1].data(), ext_[2].data(), ext_[3].data(),
                               ext_[4].data(), ext_[5].data()});
  }
  // Linear drag (physics.md §5.1): K and u at the same x^{n+1}, v^{n+1/2}, right after add();
  // kept in drag_ for this evaluation's second kick and the next step's first kick.
  drag_on_ = external_ && external_->has_drag();
  if (drag_on_ && !(drag_[0].size() == n && external_->drag_unchanged(p_))) {
    ensure_drag_storage(n);
    for (auto& d : drag_) d.assign(n, 0.0);
    external_->drag(p_, time_,
                    DragArrays{drag_[0].data(), drag_[1].data(), drag_[2].data(), drag_[3].data()});
    ++drag_gen_;  // kick_c_ no longer matches K
  }
  const auto t1 = Clock::now();
  froze_flag_ = 0;
  probe_hit_flag_ = 0;
  // The team of this step (step() picked it; initialize(): the full team from the threshold).
  // The second kick fills kick_c_ for every non-fixed slot (fixed ones never read it).
  if (kick_c_.size() < n) kick_c_.resize(n);
  const int team = steps_ > 0                            ? team_.size
                   : n >= kStepParallelMin && !team_.one ? omp_get_max_threads()
                                                         : 1;
  detail::run_team(team, [&] { force_team(kick, nullptr, n); });
  kick_nc_ = kick && drag_on_ ? n : 0;
  kick_gen_ = drag_gen_;
  if (froze_flag_) need_rebuild_ = true;
  wall_probe_active_ = probe_hit_flag_ != 0;
  times_.hooks += seconds(t0, t1);
  times_.contacts += seconds(t1, Clock::now());
}

void DemSolver::force_team(bool kick, const std::int32_t* act, std::size_t na) {
  // Both sweeps in the calling team: the implicit barrier of the pair sweep's `omp for` orders
  // it before the gather.
  const ContactChoice& c = cfg_.choice;
  if (mono_)
    dispatch(
        [&]<bool A, bool B, bool C>(BoolPack<A, B, C>) {
          pair_sweep<contact::Slots<A, B, C, false, false>, true>(act, na);
        },
        BoolPack<>{}, c.jkr, c.damping, c.tangential);
  else
    dispatch(
        [&]<bool A, bool B, bool C, bool D, bool E>(BoolPack<A, B, C, D, E>) {
          pair_sweep<contact::Slots<A, B, C, D, E>, false>(act, na);
        },
        BoolPack<>{}, c.jkr, c.damping, c.tangential, c.rolling, c.twisting);
  if (cfg_.walls.empty()) {
    particle_sweep<contact::Slots<false, false, false, false, false>, false>(kick, act, na);
  } else {
    dispatch(
        [&]<bool A, bool B, bool C, bool D, bool E>(BoolPack<A, B, C, D, E>) {
          particle_sweep<contact::Slots<A, B, C, D, E>, true>(kick, act, na);
        },
        BoolPack<>{}, c.wall_jkr, c.damping, c.tangential, c.rolling && c.wall_jkr, c.twisting);
  }
}

DemStats DemSolver::stats() const {
  DemStats s;
  const ParticleStore& P = p_;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Real v2 = P.vx[i] * P.vx[i] + P.vy[i] * P.vy[i] + P.vz[i] * P.vz[i];
    const Real w2 = P.wx[i] * P.wx[i] + P.wy[i] * P.wy[i] + P.wz[i] * P.wz[i];
    s.kinetic_energy += 0.5 * P.m[i] * v2 + 0.5 * w2 / P.inv_I[i];
    s.max_speed = std::max(s.max_speed, std::sqrt(v2));
    s.frozen += (P.flags[i] & kFrozen) ? 1 : 0;
    for (int w = 0; w < P.n_walls; ++w)
      s.wall_contacts +=
          P.wall_hist[i * static_cast<std::size_t>(P.n_walls) + static_cast<std::size_t>(w)].active;
  }
  for (const auto& h : hist_) s.contacts += h.active;
  return s;
}

std::vector<std::int32_t> DemSolver::contacts_per_particle() const {
  std::vector<std::int32_t> c(p_.size(), 0);
  for (std::size_t k = 0; k < hist_.size(); ++k)
    if (hist_[k].active)
      ++c[static_cast<std::size_t>(nl_.pi[k])], ++c[static_cast<std::size_t>(nl_.pj[k])];
  for (std::size_t i = 0; i < p_.size(); ++i)
    for (int w = 0; w < p_.n_walls; ++w)
      c[i] += p_.wall_hist[i * static_cast<std::size_t>(p_.n_walls) + static_cast<std::size_t>(w)]
                  .active;
  return c;
}

std::vector<std::int32_t> DemSolver::aggregate_labels() const {
  // Union-find over the active contacts, labelled by the smallest id (physics.md §7; the one
  // implementation is analysis/kernels/union_find.hpp).
  std::vector<std::array<std::int32_t, 2>> edges;
  active_contacts(edges);
  std::vector<std::int64_t> labels(p_.size()), scratch;
  analysis::UnionFind uf;
  analysis::component_min_labels(p_.size(), edges, p_.id.data(), uf, scratch, labels.data());
  return std::vector<std::int32_t>(labels.begin(), labels.end());
}

void DemSolver::active_contacts(std::vector<std::array<std::int32_t, 2>>& out) const {
  out.clear();
  for (std::size_t k = 0; k < hist_.size(); ++k)
    if (hist_[k].active) out.push_back({nl_.pi[k], nl_.pj[k]});
}

DemSolver::PairProbe DemSolver::probe_pair(std::int64_t id_a, std::int64_t id_b) const {
  PairProbe pr;
  const std::uint64_t key = pair_key(id_a, id_b);
  for (std::size_t k = 0; k < key_.size(); ++k) {
    if (key_[k] != key) continue;
    const auto i = static_cast<std::size_t>(nl_.pi[k]), j = static_cast<std::size_t>(nl_.pj[k]);
    V3 d = pair_vector(static_cast<std::int64_t>(k));
    const Real dist = norm(d);
    V3 F = touch_[k] ? pf_[k].F : V3{};    // on the first particle
    if (p_.id[i] != id_a) F = -F, d = -d;  // now: force on a, d from a to b
    const V3 nn = (1.0 / dist) * d;
    pr.listed = true;
    pr.active = hist_[k].active;
    pr.delta = p_.r[i] + p_.r[j] - dist;
    pr.F_n = -dot(F, nn);
    pr.F_t = norm(F + pr.F_n * nn);
    pr.a = hist_[k].a;
    return pr;
  }
  return pr;
}

Real DemSolver::max_overlap_ratio() const {
  Real worst = 0;
  for (std::size_t k = 0; k < hist_.size(); ++k) {
    if (!hist_[k].active) continue;
    const auto i = static_cast<std::size_t>(nl_.pi[k]), j = static_cast<std::size_t>(nl_.pj[k]);
    const Real delta = p_.r[i] + p_.r[j] - norm(pair_vector(static_cast<std::int64_t>(k)));
    worst = std::max(worst, delta / std::min(p_.r[i], p_.r[j]));
  }
  return worst;
}

std::size_t DemSolver::memory_bytes() const {
  return p_.size() * p_.bytes_per_particle() + p_.size() * (drag_on_ ? 4 : 0) * sizeof(Real) +
         pc_.size() *
             (sizeof(PairConst) + sizeof(ContactHistory) + sizeof(PairForce) + 8 + 1 + 9 + 4);
}

}  // namespace lbdem::dem
