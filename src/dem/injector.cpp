// The particle injector: due count, non-overlapping insertion, checkpoint state.
#include "lbdem/dem/injector.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lbdem/io/state.hpp"

namespace lbdem::dem {

namespace {

/// Midpoint cells across the section for Q: 2D 4096 (relative error 1/(2m²) ≈ 3e-8 for a
/// parabola); 3D 256 radial × 1024 azimuthal for a pipe (1/(2m²) ≈ 8e-6), 256 × 256 otherwise.
int flux_cells(int dim) {
  return dim == 2 ? 4096 : 256;
}

/// Margin on the sampled maximum of u_x for the rejection bound (the midpoint grid misses the
/// true maximum by O(h²); an interpolated LBM field may peak between samples).
constexpr Real kBoundMargin = 1.05;

}  // namespace

Injector::Injector(const InjectSpec& spec, const scene::Geometry& g) : spec_(spec) {
  sec_.dim = g.dimension;
  sec_.pipe = g.shape == scene::Shape::kPipe;
  for (int a = 0; a < 3; ++a) sec_.lo[a] = g.lo[a], sec_.hi[a] = g.hi[a];
  for (int a = 1; a < 3; ++a) sec_.wall[a] = a < g.dimension && g.wall_on(a);
  sec_.yc = g.axis_yz[0], sec_.zc = g.axis_yz[1], sec_.R = g.radius;
  periodic_ = g.periodic;
  box_lo_ = g.lo, box_hi_ = g.hi;
  x_lo_ = g.lo[0];
  if (spec_.slab <= 0) spec_.slab = spec_.diameter;
  volume_ = g.length() * (sec_.pipe          ? kPi * g.radius * g.radius
                          : g.dimension == 3 ? g.extent(1) * g.extent(2)
                                             : g.extent(1));
}

Real Injector::mean_measure() const {
  return inlet::mean_particle_measure(sec_.dim, spec_.diameter, spec_.polydispersity);
}

Real Injector::expected_count() const {
  return spec_.solid_fraction * volume_ / mean_measure();
}

Real Injector::ux(Real x, Real y, Real z) const {
  const double p[3] = {x, y, z};
  double u[3] = {0, 0, 0};
  flow_(p, u);
  return u[0];
}

Injector::Rates Injector::compute_rates() const {
  if (!flow_) throw std::logic_error("injector: no inlet flow set");
  Rates r;
  // Q at the mid-plane of the insertion slab (a developed flow has the same Q on every plane).
  const Real x = x_lo_ + 0.5 * spec_.diameter + 0.5 * spec_.slab;
  r.Q = inlet::section_flux(
      sec_, x, [this](Real a, Real b, Real c) { return ux(a, b, c); }, flux_cells(sec_.dim),
      &r.u_max);
  r.rate = spec_.rate > 0 ? spec_.rate
                          : inlet::mean_flux_rate(spec_.solid_fraction, r.Q, mean_measure());
  const inlet::CentreMoments c = inlet::centre_moments(
      sec_, x, [this](Real a, Real b, Real cc) { return ux(a, b, cc); }, flux_cells(sec_.dim),
      0.5 * spec_.diameter);
  const Real L = box_hi_[0] - box_lo_[0];
  if (c.flux > 0 && c.area > 0)
    r.steady_count = r.rate * L * (spec_.flux_weighted ? c.area / c.flux : c.inv_u / c.area);
  return r;
}

void Injector::start_injection(const ParticleStore&) {
  const Rates r = compute_rates();
  q_ = r.Q;
  u_bound_ = kBoundMargin * r.u_max;
  rate_ = r.rate;
  started_ = true;
}

long Injector::inject(ParticleStore& p, Real t) {
  if (!have_last_) {
    have_last_ = true;
    last_t_ = t;
    std::int64_t max_id = -1;
    for (std::size_t i = 0; i < p.size(); ++i) max_id = std::max(max_id, p.id[i]);
    if (next_id_ < 0) next_id_ = max_id + 1;
  }
  if (t < spec_.start) {
    last_t_ = t;
    return 0;
  }
  if (!started_) start_injection(p);
  due_ += rate_ * std::max<Real>(0, t - std::max(last_t_, spec_.start));
  last_t_ = t;
  if (due_ < 1) return 0;
  // Particles that can touch a new one: rear edge before the slab's far end + a new diameter.
  const Real r_new = 0.5 * spec_.diameter * (1 + spec_.polydispersity);
  const Real reach = x_lo_ + spec_.slab + 2 * r_new;
  std::vector<std::size_t> near;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] - p.r[i] < reach) near.push_back(i);
  long n = 0;
  while (due_ >= 1) {
    if (!place(p, near)) {
      ++delays_;  // stays due: tried again at the next call
      break;
    }
    near.push_back(p.size() - 1);
    due_ -= 1;
    ++n;
  }
  return n;
}

bool Injector::place(ParticleStore& p, const std::vector<std::size_t>& near) {
  const auto seed = spec_.seed;
  const auto serial = static_cast<std::uint64_t>(serial_);
  const Real r = inlet::draw_radius(seed, serial, spec_.diameter, spec_.polydispersity);
  const int dim = sec_.dim;
  auto u_of = [this](Real a, Real b, Real c) { return ux(a, b, c); };
  for (long long k = 0; k < spec_.max_attempts; ++k, ++attempt_) {
    Real x[3];
    if (!inlet::draw_centre(sec_, seed, serial, static_cast<std::uint64_t>(attempt_), x_lo_,
                            spec_.slab, r, spec_.flux_weighted, u_bound_, u_of, x))
      continue;
    bool free = true;
    for (std::size_t j : near) {
      const Real c[3] = {p.x[j], p.y[j], p.z[j]};
      Real s2 = 0;
      for (int a = 0; a < dim; ++a) {
        Real d = x[a] - c[a];
        if (periodic_[a]) {
          const Real L = box_hi_[a] - box_lo_[a];
          d -= L * std::round(d / L);
        }
        s2 += d * d;
      }
      const Real rr = r + p.r[j];
      if (s2 < rr * rr) {
        free = false;
        break;
      }
    }
    if (!free) continue;
    double u[3] = {0, 0, 0};
    flow_(x, u);
    if (dim == 2) u[2] = 0;
    p.add(next_id_++, x[0], x[1], x[2], u[0], u[1], u[2], r, spec_.density);
    ++serial_;
    attempt_ = 0;
    ++injected_;
    return true;
  }
  return false;
}

// One named scalar per entry ("particles/inject/serial", ...): the HDF5 file lists them by name.
void Injector::save(io::State& s, const std::string& prefix) const {
  auto i64 = [&](const char* n, long long v) {
    s.put_scalar(prefix + n, static_cast<std::int64_t>(v));
  };
  i64("serial", serial_);
  i64("attempt", attempt_);
  i64("injected", injected_);
  i64("delays", delays_);
  i64("next_id", next_id_);
  i64("started", started_ ? 1 : 0);
  i64("have_last", have_last_ ? 1 : 0);
  s.put_scalar(prefix + "due", due_);
  s.put_scalar(prefix + "last_time", last_t_);
  s.put_scalar(prefix + "flow_rate", q_);
  s.put_scalar(prefix + "u_bound", u_bound_);
  s.put_scalar(prefix + "rate", rate_);
}

void Injector::load(const io::State& s, const std::string& prefix) {
  auto i64 = [&](const char* n) { return s.integer(prefix + n); };
  serial_ = i64("serial");
  attempt_ = i64("attempt");
  injected_ = i64("injected");
  delays_ = i64("delays");
  next_id_ = i64("next_id");
  started_ = i64("started") != 0;
  have_last_ = i64("have_last") != 0;
  due_ = s.scalar(prefix + "due");
  last_t_ = s.scalar(prefix + "last_time");
  q_ = s.scalar(prefix + "flow_rate");
  u_bound_ = s.scalar(prefix + "u_bound");
  rate_ = s.scalar(prefix + "rate");
}

}  // namespace lbdem::dem
