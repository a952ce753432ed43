#include "lbdem/dem/particle_store.hpp"

#include <algorithm>
#include <utility>

namespace lbdem::dem {

std::size_t ParticleStore::add(std::int64_t pid, Real px, Real py, Real pz, Real pvx, Real pvy,
                               Real pvz, Real radius, Real density, std::uint8_t f) {
  const Real mass = 4.0 / 3.0 * kPi * radius * radius * radius * density;  // physics.md §4.1
  const Real inertia = 0.4 * mass * radius * radius;
  x.push_back(px), y.push_back(py), z.push_back(pz);
  vx.push_back(pvx), vy.push_back(pvy), vz.push_back(pvz);
  v0x.push_back(pvx), v0y.push_back(pvy), v0z.push_back(pvz);
  wx.push_back(0), wy.push_back(0), wz.push_back(0);
  fx.push_back(0), fy.push_back(0), fz.push_back(0);
  tx.push_back(0), ty.push_back(0), tz.push_back(0);
  r.push_back(radius);
  m.push_back(mass);
  inv_m.push_back(1.0 / mass);
  inv_I.push_back(1.0 / inertia);
  id.push_back(pid);
  flags.push_back(f);
  aggregate.push_back(-1);
  xb.push_back(px), yb.push_back(py), zb.push_back(pz);
  for (int w = 0; w < n_walls; ++w) wall_hist.emplace_back();
  if (drag_accumulators)
    for (auto* a : {&jx, &jy, &jz, &kdt}) a->push_back(0);
  return x.size() - 1;
}

void ParticleStore::set_drag_accumulators(bool on) {
  drag_accumulators = on;
  for (auto* a : {&jx, &jy, &jz, &kdt}) {
    if (on) {
      a->assign(size(), 0.0);
    } else {
      a->clear();
      a->shrink_to_fit();
    }
  }
}

void ParticleStore::clear_drag_accumulators() {
  for (auto* a : {&jx, &jy, &jz, &kdt}) std::fill(a->begin(), a->end(), 0.0);
}

namespace {
template <class T>
void apply_perm(std::vector<T>& a, const std::vector<std::int32_t>& perm, std::vector<T>& tmp) {
  tmp.resize(perm.size());
  for (std::size_t k = 0; k < perm.size(); ++k) tmp[k] = a[static_cast<std::size_t>(perm[k])];
  a.swap(tmp);
}
}  // namespace

void ParticleStore::permute(const std::vector<std::int32_t>& perm) {
  thread_local std::vector<Real> tr;
  for (auto* a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &r, &m, &inv_m, &inv_I, &xb, &yb, &zb})
    apply_perm(*a, perm, tr);
  // v^n: a rebuild comes between the first half kick and the force evaluation of its step.
  for (auto* a : {&v0x, &v0y, &v0z}) apply_perm(*a, perm, tr);
  if (drag_accumulators)
    for (auto* a : {&jx, &jy, &jz, &kdt}) apply_perm(*a, perm, tr);
  // Forces and torques are recomputed right after every rebuild: no need to carry them.
  for (auto* a : {&fx, &fy, &fz, &tx, &ty, &tz}) a->resize(perm.size());
  std::vector<std::int64_t> ti;
  apply_perm(id, perm, ti);
  std::vector<std::uint8_t> tf;
  apply_perm(flags, perm, tf);
  std::vector<std::int32_t> ta;
  apply_perm(aggregate, perm, ta);
  if (n_walls > 0) {
    std::vector<ContactHistory> th(perm.size() * static_cast<std::size_t>(n_walls));
    for (std::size_t k = 0; k < perm.size(); ++k)
      for (int w = 0; w < n_walls; ++w)
        th[k * n_walls + w] = wall_hist[static_cast<std::size_t>(perm[k]) * n_walls + w];
    wall_hist.swap(th);
  }
}

std::size_t ParticleStore::bytes_per_particle() const {
  return (25 + (drag_accumulators ? 4 : 0)) * sizeof(Real) + sizeof(std::int64_t) + 1 + 4 +
         static_cast<std::size_t>(n_walls) * sizeof(ContactHistory);
}

}  // namespace lbdem::dem
