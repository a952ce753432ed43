// Checkpoint of the DEM (DemSolver::save/load, NeighborList::save/load): everything the next
// step reads, so that a restart takes exactly the floating-point path of the uninterrupted run
// (physics.md §4.9). What is left out is rebuilt from what is stored: the packed positions
// posr_ (= x, y, z, r between steps) and the neighbour grid's cell arrays (recomputed by the
// next sort_order()); scratch (perm_, old_keys_) is not state.
#include <cstring>
#include <type_traits>

#include "lbdem/dem/dem_solver.hpp"
#include "lbdem/io/state.hpp"

namespace lbdem::dem {

namespace {

using io::State;
using io::StateError;

/// A struct of Reals (V3 pairs, PairConst, ContactOut) as a flat double array.
template <class T>
std::vector<double> flat(const std::vector<T>& v) {
  static_assert(std::is_trivially_copyable_v<T> && sizeof(T) % sizeof(double) == 0);
  std::vector<double> out(v.size() * (sizeof(T) / sizeof(double)));
  if (!v.empty()) std::memcpy(out.data(), v.data(), v.size() * sizeof(T));
  return out;
}

template <class T>
void unflat(const State& s, const std::string& name, std::size_t n, std::vector<T>& out) {
  static_assert(std::is_trivially_copyable_v<T> && sizeof(T) % sizeof(double) == 0);
  const auto& d = s.get<double>(name, n * (sizeof(T) / sizeof(double)));
  out.resize(n);
  if (n) std::memcpy(static_cast<void*>(out.data()), d.data(), n * sizeof(T));
}

/// Contact histories as 8 doubles each (a, ξ_s, ξ_R, ξ_T) plus the active flags and the owed
/// dipole halves: field by field, so struct padding never reaches the file.
void put_history(State& s, const std::string& name, const std::vector<ContactHistory>& h) {
  std::vector<double> d;
  d.reserve(8 * h.size());
  std::vector<std::uint8_t> act(h.size());
  std::vector<double> pend(h.size());
  for (std::size_t k = 0; k < h.size(); ++k) {
    const ContactHistory& c = h[k];
    d.insert(d.end(), {c.a, c.xs[0], c.xs[1], c.xs[2], c.xr[0], c.xr[1], c.xr[2], c.xt});
    act[k] = c.active;
    pend[k] = c.pending;
  }
  s.put(name, std::move(d));
  s.put(name + "_active", std::move(act));
  s.put(name + "_pending", std::move(pend));
}

void get_history(const State& s, const std::string& name, std::size_t n,
                 std::vector<ContactHistory>& h) {
  const auto& d = s.get<double>(name, 8 * n);
  const auto& act = s.get<std::uint8_t>(name + "_active", n);
  h.assign(n, ContactHistory{});
  for (std::size_t k = 0; k < n; ++k) {
    const double* q = &d[8 * k];
    ContactHistory& c = h[k];
    c.a = q[0];
    for (int a = 0; a < 3; ++a) c.xs[a] = q[1 + a], c.xr[a] = q[4 + a];
    c.xt = q[7];
    c.active = act[k];
  }
  // The onset dipole's owed half (docs/dem.md, "Contact events"); checkpoints written before
  // it have none, and a contact formed in their last step continues without it.
  if (s.has(name + "_pending")) {
    const auto& p = s.get<double>(name + "_pending", n);
    for (std::size_t k = 0; k < n; ++k) h[k].pending = static_cast<float>(p[k]);
  }
}

std::vector<double> v3(V3 v) {
  return {v.x, v.y, v.z};
}

}  // namespace

void NeighborList::save(State& s, const std::string& prefix) const {
  s.put(prefix + "pi", pi);
  s.put(prefix + "pj", pj);
  s.put(prefix + "shift_code", shift_code);
  s.put(prefix + "first", first);
  s.put(prefix + "in_first", in_first);
  s.put(prefix + "in_pair", in_pair);
}

void NeighborList::load(const State& s, const std::string& prefix, std::size_t n) {
  pi = s.get<std::int32_t>(prefix + "pi");
  const std::size_t np = pi.size();
  pj = s.get<std::int32_t>(prefix + "pj", np);
  shift_code = s.get<std::uint8_t>(prefix + "shift_code", np);
  first = s.get<std::int64_t>(prefix + "first", n + 1);
  in_first = s.get<std::int64_t>(prefix + "in_first", n + 1);
  in_pair = s.get<std::int32_t>(prefix + "in_pair", np);
  if (first.back() != static_cast<std::int64_t>(np) ||
      in_first.back() != static_cast<std::int64_t>(np))
    throw StateError("checkpoint entries '" + prefix + "first'/'" + prefix +
                     "in_first' do not end at the pair count " + std::to_string(np));
  for (std::size_t k = 0; k < np; ++k)
    if (pi[k] < 0 || pj[k] < 0 || std::size_t(pi[k]) >= n || std::size_t(pj[k]) >= n ||
        shift_code[k] >= 27)
      throw StateError("checkpoint entry '" + prefix + "pi'/'pj' names a slot beyond the " +
                       std::to_string(n) + " particles");
}

void DemSolver::save(State& s, const std::string& prefix) const {
  const ParticleStore& P = p_;
  const std::string st = prefix + "store/";
  const std::pair<const char*, const std::vector<Real>*> reals[] = {
      {"x", &P.x},    {"y", &P.y},   {"z", &P.z},         {"vx", &P.vx},       {"vy", &P.vy},
      {"vz", &P.vz},  {"wx", &P.wx}, {"wy", &P.wy},       {"wz", &P.wz},       {"fx", &P.fx},
      {"fy", &P.fy},  {"fz", &P.fz}, {"tx", &P.tx},       {"ty", &P.ty},       {"tz", &P.tz},
      {"r", &P.r},    {"m", &P.m},   {"inv_m", &P.inv_m}, {"inv_I", &P.inv_I}, {"xb", &P.xb},
      {"yb", &P.yb},  {"zb", &P.zb}, {"jx", &P.jx},       {"jy", &P.jy},       {"jz", &P.jz},
      {"kdt", &P.kdt}};
  for (const auto& [n, v] : reals) s.put(st + n, *v);
  s.put(st + "id", P.id);
  s.put(st + "flags", P.flags);
  s.put(st + "aggregate", P.aggregate);
  s.put_scalar(st + "n_walls", std::int64_t{P.n_walls});
  s.put(st + "drag_accumulators", std::vector<std::uint8_t>{P.drag_accumulators});
  put_history(s, st + "wall_hist", P.wall_hist);

  nl_.save(s, prefix + "neighbors/");

  const std::string pr = prefix + "pairs/";
  s.put(pr + "const", flat(pc_));
  s.put(pr + "mono_const", flat(std::vector<PairConst>{mono_c_}));
  put_history(s, pr + "hist", hist_);
  s.put(pr + "key", key_);
  s.put(pr + "first_min", first_min_);
  s.put(pr + "force", flat(pf_));
  s.put(pr + "touch", touch_);

  const std::string hk = prefix + "hook/";
  for (int a = 0; a < 6; ++a) s.put(hk + "ext" + std::to_string(a), ext_[a]);
  for (int a = 0; a < 4; ++a) s.put(hk + "drag" + std::to_string(a), drag_[a]);

  const std::string sv = prefix + "solver/";
  s.put_scalar(sv + "time", time_);
  s.put_scalar(sv + "dt", cfg_.dt);
  s.put(sv + "gravity", v3(cfg_.gravity));
  s.put(sv + "counters", std::vector<std::int64_t>{steps_, removed_, rebuilds_});
  s.put(sv + "flags", std::vector<std::uint8_t>{need_rebuild_, initialized_, drag_on_, mono_,
                                                wall_probe_active_});
  s.put(sv + "wall_probe", flat(std::vector<contact::ContactOut>{wall_probe_out_}));
}

void DemSolver::load(const State& s, const std::string& prefix) {
  ParticleStore& P = p_;
  const std::string st = prefix + "store/";
  const std::size_t n = s.get<Real>(st + "x").size();
  const auto nw = s.integer(st + "n_walls");
  if (nw != static_cast<std::int64_t>(cfg_.walls.size()))
    throw StateError("checkpoint entry '" + st + "n_walls' is " + std::to_string(nw) +
                     ", this deck has " + std::to_string(cfg_.walls.size()) + " walls");
  const bool acc = s.get<std::uint8_t>(st + "drag_accumulators", 1)[0] != 0;
  const std::pair<const char*, std::vector<Real>*> reals[] = {
      {"x", &P.x},   {"y", &P.y},   {"z", &P.z},         {"vx", &P.vx},       {"vy", &P.vy},
      {"vz", &P.vz}, {"wx", &P.wx}, {"wy", &P.wy},       {"wz", &P.wz},       {"fx", &P.fx},
      {"fy", &P.fy}, {"fz", &P.fz}, {"tx", &P.tx},       {"ty", &P.ty},       {"tz", &P.tz},
      {"r", &P.r},   {"m", &P.m},   {"inv_m", &P.inv_m}, {"inv_I", &P.inv_I}, {"xb", &P.xb},
      {"yb", &P.yb}, {"zb", &P.zb}};
  for (const auto& [name, v] : reals) *v = s.get<Real>(st + name, n);
  P.v0x = P.vx, P.v0y = P.vy, P.v0z = P.vz;  // within-step only: the next first kick writes it
  for (auto [name, v] : {std::pair{"jx", &P.jx}, std::pair{"jy", &P.jy}, std::pair{"jz", &P.jz},
                         std::pair{"kdt", &P.kdt}})
    *v = s.get<Real>(st + name, acc ? n : 0);
  P.drag_accumulators = acc;
  P.id = s.get<std::int64_t>(st + "id", n);
  P.flags = s.get<std::uint8_t>(st + "flags", n);
  P.aggregate = s.get<std::int32_t>(st + "aggregate", n);
  P.n_walls = static_cast<int>(nw);
  get_history(s, st + "wall_hist", n * static_cast<std::size_t>(nw), P.wall_hist);

  nl_.load(s, prefix + "neighbors/", n);
  const std::size_t np = nl_.pi.size();

  const std::string pr = prefix + "pairs/";
  const auto& sv_flags = s.get<std::uint8_t>(prefix + "solver/flags", 5);
  mono_ = sv_flags[3] != 0;
  unflat(s, pr + "const", mono_ ? 0 : np, pc_);
  std::vector<PairConst> mc;
  unflat(s, pr + "mono_const", 1, mc);
  mono_c_ = mc[0];
  get_history(s, pr + "hist", np, hist_);
  key_ = s.get<std::uint64_t>(pr + "key", np);
  first_min_ = s.get<std::uint8_t>(pr + "first_min", np);
  unflat(s, pr + "force", np, pf_);
  touch_ = s.get<std::uint8_t>(pr + "touch", np);

  const std::string hk = prefix + "hook/";
  for (int a = 0; a < 6; ++a) ext_[a] = s.get<Real>(hk + "ext" + std::to_string(a));
  for (int a = 0; a < 4; ++a) drag_[a] = s.get<Real>(hk + "drag" + std::to_string(a));

  const std::string sv = prefix + "solver/";
  time_ = s.scalar(sv + "time");
  const Real dt = s.scalar(sv + "dt");
  if (std::memcmp(&dt, &cfg_.dt, sizeof dt) != 0)
    throw StateError("checkpoint entry '" + sv + "dt' (" + std::to_string(dt) +
                     " s) differs from this run's DEM step (" + std::to_string(cfg_.dt) + " s)");
  const auto& g = s.get<Real>(sv + "gravity", 3);
  cfg_.gravity = V3{g[0], g[1], g[2]};
  const auto& c = s.get<std::int64_t>(sv + "counters", 3);
  steps_ = c[0], removed_ = c[1], rebuilds_ = c[2];
  need_rebuild_ = sv_flags[0] != 0;
  initialized_ = sv_flags[1] != 0;
  drag_on_ = sv_flags[2] != 0;
  wall_probe_active_ = sv_flags[4] != 0;
  std::vector<contact::ContactOut> wp;
  unflat(s, sv + "wall_probe", 1, wp);
  wall_probe_out_ = wp[0];
  // Between steps the packed positions are the store's (the drift and every rebuild refresh
  // them); the next drift rewrites them all before the pair sweep reads them.
  pack_all();
  perm_.clear();
  old_keys_.clear();
}

}  // namespace lbdem::dem
