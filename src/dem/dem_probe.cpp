#include "dem_probe.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "lbdem/dem/contact/kernels/hertz.hpp"
#include "lbdem/dem/contact/kernels/jkr.hpp"

namespace lbdem::dem {

namespace {

std::size_t slot_of(const ParticleStore& p, std::int64_t id) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id) return i;
  return static_cast<std::size_t>(-1);
}

V3 pos(const ParticleStore& p, std::size_t i) {
  return {p.x[i], p.y[i], p.z[i]};
}
V3 vel(const ParticleStore& p, std::size_t i) {
  return {p.vx[i], p.vy[i], p.vz[i]};
}

/// Minimum-image vector from particle a to particle b.
V3 separation(const DemSolver& s, std::size_t a, std::size_t b) {
  const ParticleStore& p = s.particles();
  V3 d = pos(p, b) - pos(p, a);
  const auto& c = s.config();
  Real* comp[3] = {&d.x, &d.y, &d.z};
  for (int k = 0; k < 3; ++k)
    if (c.periodic[k]) {
      const Real L = c.hi[k] - c.lo[k];
      *comp[k] -= L * std::round(*comp[k] / L);
    }
  return d;
}

Real x_break(const contact::ContactMaterial& m) {
  return m.break_ratio < -0.9 ? std::cbrt(1.0 / 36.0) : std::cbrt(0.25);
}

int nearest_wall(const DemSolver& s, std::size_t i) {
  const auto& walls = s.config().walls;
  const ParticleStore& p = s.particles();
  int best = -1;
  Real bd = 1e300;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const auto g = wall_geometry(walls[w], pos(p, i), p.r[i]);
    if (-g.delta < bd) bd = -g.delta, best = static_cast<int>(w);
  }
  return best;
}

/// Head-on collision of particles 0 and 1, or of particle 0 with its nearest wall.
class CollisionProbe : public ValidationProbe {
 public:
  CollisionProbe(DemSolver& s, bool wall, Real e) : wall_(wall), e_in_(e) {
    const ParticleStore& p = s.particles();
    a_ = slot_of(p, 0);
    if (wall_) w_ = nearest_wall(s, a_);
  }
  void update(const DemSolver& s) override {
    const ParticleStore& p = s.particles();
    const std::size_t a = slot_of(p, 0);
    Real delta, vn;
    bool active;
    if (wall_) {
      const auto g =
          wall_geometry(s.config().walls[static_cast<std::size_t>(w_)], pos(p, a), p.r[a]);
      delta = g.delta;
      vn = dot(vel(p, a), g.n);
      active = p.wall_hist[a * static_cast<std::size_t>(p.n_walls) + static_cast<std::size_t>(w_)]
                   .active;
      m_ = p.m[a], R_ = g.R_eff;
    } else {
      const std::size_t b = slot_of(p, 1);
      const V3 d = separation(s, a, b);
      const Real dist = norm(d);
      const V3 n = (1.0 / dist) * d;
      delta = p.r[a] + p.r[b] - dist;
      vn = dot(vel(p, a) - vel(p, b), n);
      active = s.probe_pair(0, 1).active;
      const bool fa = p.flags[a] & (kFrozen | kDriven), fb = p.flags[b] & (kFrozen | kDriven);
      m_ = fa ? p.m[b] : fb ? p.m[a] : p.m[a] * p.m[b] / (p.m[a] + p.m[b]);
      R_ = p.r[a] * p.r[b] / (p.r[a] + p.r[b]);
    }
    const Real t = s.time();
    if (active) ++active_steps_;
    if (first_) {
      ke0_ = s.stats().kinetic_energy;
      first_ = false;
    }
    if (!started_) {
      if (active) {
        started_ = true;
        t_start_ = delta_prev_ < 0 && delta >= 0
                       ? t_prev_ + (t - t_prev_) * (-delta_prev_) / (delta - delta_prev_)
                       : t;
      } else {
        v_before_ = vn;
      }
    } else if (!ended_) {
      if (!active) {
        ended_ = true;
        t_end_ = delta_prev_ > 0 && delta <= 0
                     ? t_prev_ + (t - t_prev_) * delta_prev_ / (delta_prev_ - delta)
                     : t;
      }
    }
    if (ended_) v_after_ = -vn;
    delta_prev_ = delta, t_prev_ = t;
    ke_end_ = 0;
    (void)ke_end_;
  }
  void results(const DemSolver& s, scene::NamedValues& out) const override {
    const auto& c = s.config();
    const contact::ContactMaterial& mat = wall_ ? c.wall : c.pair;
    const bool jkr = wall_ ? c.choice.wall_jkr : c.choice.jkr;
    const Real e = ended_ ? v_after_ / v_before_ : 0.0;
    out.emplace_back("impact_speed", v_before_);
    out.emplace_back("steps_per_contact", static_cast<double>(active_steps_));
    out.emplace_back("contact_started", started_ ? 1.0 : 0.0);
    out.emplace_back("stuck", started_ && !ended_ ? 1.0 : 0.0);
    out.emplace_back("restitution", e);
    if (ended_) out.emplace_back("contact_time", t_end_ - t_start_);
    if (!jkr) {
      // SJKR (k_coh > 0): no closed-form contact time, and the dashpot's e(α) is Hertz's; an
      // undamped SJKR collision is elastic (no hysteresis: the well gives back what it took).
      const bool coh = mat.k_coh > 0;
      if (!coh) {
        const Real tc = contact::hertz_collision_time(m_, R_, mat.E, v_before_);
        out.emplace_back("contact_time_analytic", tc);
        if (ended_) out.emplace_back("contact_time_error", std::fabs(t_end_ - t_start_ - tc) / tc);
      }
      if (!coh || !c.choice.damping) {
        const Real e_exp = c.choice.damping ? e_in_ : 1.0;
        out.emplace_back("restitution_expected", e_exp);
        out.emplace_back("restitution_error", std::fabs(e - e_exp));
      }
      const Real ke = s.stats().kinetic_energy;
      out.emplace_back("energy_error", std::fabs(ke - ke0_) / ke0_);
    } else {
      const auto k = contact::jkr_constants(R_, mat.E, mat.gamma);
      const Real Vs = contact::jkr_sticking_velocity(k, m_, x_break(mat));
      const Real e_exp = v_before_ > Vs ? std::sqrt(1 - (Vs / v_before_) * (Vs / v_before_)) : 0.0;
      out.emplace_back("sticking_velocity", Vs);
      out.emplace_back("restitution_expected", e_exp);
      out.emplace_back("restitution_error", std::fabs(e - e_exp));
    }
  }

 private:
  bool wall_;
  Real e_in_;
  std::size_t a_ = 0;
  int w_ = -1;
  bool first_ = true, started_ = false, ended_ = false;
  Real delta_prev_ = -1, t_prev_ = 0, t_start_ = 0, t_end_ = 0, v_before_ = 0, v_after_ = 0;
  Real ke0_ = 0, ke_end_ = 0, m_ = 0, R_ = 0;
  long active_steps_ = 0;
};

/// Quasi-static pull-off of particles 0 (frozen) and 1 (driven): max tensile force and the
/// overlap at which the contact breaks.
class PulloffProbe : public ValidationProbe {
 public:
  void update(const DemSolver& s) override {
    const auto pr = s.probe_pair(0, 1);
    if (pr.active) {
      ++active_steps_;
      was_active_ = true;
      min_Fn_ = std::min(min_Fn_, pr.F_n);
    } else if (was_active_ && !broke_) {
      broke_ = true;
      const ParticleStore& p = s.particles();
      const std::size_t a = slot_of(p, 0), b = slot_of(p, 1);
      delta_break_ = p.r[a] + p.r[b] - norm(separation(s, a, b));
    }
    const ParticleStore& p = s.particles();
    const std::size_t a = slot_of(p, 0), b = slot_of(p, 1);
    R_ = p.r[a] * p.r[b] / (p.r[a] + p.r[b]);
  }
  void results(const DemSolver& s, scene::NamedValues& out) const override {
    const auto& m = s.config().pair;
    if (m.k_coh > 0) {  // SJKR: the largest attraction, and the contact ends at δ = 0
      const Real F = contact::sjkr_max_pull(m.k_coh, R_, m.E);
      const Real dm = contact::sjkr_peak_overlap(m.k_coh, R_, m.E);
      out.emplace_back("pulloff_force", F);
      out.emplace_back("steps_per_contact", static_cast<double>(active_steps_));
      out.emplace_back("max_tensile_force", -min_Fn_);
      out.emplace_back("pulloff_force_error", std::fabs(-min_Fn_ - F) / F);
      out.emplace_back("critical_overlap", dm);
      out.emplace_back("broke", broke_ ? 1.0 : 0.0);
      if (broke_) {
        out.emplace_back("detachment_overlap", delta_break_);
        out.emplace_back("detachment_overlap_error", std::fabs(delta_break_) / dm);
      }
      return;
    }
    const auto k = contact::jkr_constants(R_, m.E, m.gamma);
    out.emplace_back("pulloff_force", k.F_c);
    out.emplace_back("steps_per_contact", static_cast<double>(active_steps_));
    out.emplace_back("max_tensile_force", -min_Fn_);
    out.emplace_back("pulloff_force_error", std::fabs(-min_Fn_ - k.F_c) / k.F_c);
    out.emplace_back("critical_overlap", k.delta_c);
    out.emplace_back("broke", broke_ ? 1.0 : 0.0);
    if (broke_) {
      out.emplace_back("detachment_overlap", delta_break_);
      out.emplace_back("detachment_overlap_error",
                       std::fabs(delta_break_ - m.break_ratio * k.delta_c) / k.delta_c);
    }
  }

 private:
  bool was_active_ = false, broke_ = false;
  Real min_Fn_ = 0, delta_break_ = 0, R_ = 0;
  long active_steps_ = 0;
};

/// Two particles released at δ = 0 settle (damped) at the zero-load equilibrium a0, δ0.
class EquilibriumProbe : public ValidationProbe {
 public:
  void update(const DemSolver&) override {}
  void results(const DemSolver& s, scene::NamedValues& out) const override {
    const ParticleStore& p = s.particles();
    const std::size_t a = slot_of(p, 0), b = slot_of(p, 1);
    const Real R = p.r[a] * p.r[b] / (p.r[a] + p.r[b]);
    const auto k = contact::jkr_constants(R, s.config().pair.E, s.config().pair.gamma);
    const Real delta = p.r[a] + p.r[b] - norm(separation(s, a, b));
    const Real d0 = k.a0 * k.a0 / (3 * R);
    const auto pr = s.probe_pair(0, 1);
    out.emplace_back("equilibrium_overlap", delta);
    out.emplace_back("equilibrium_overlap_analytic", d0);
    out.emplace_back("equilibrium_overlap_error", std::fabs(delta - d0) / d0);
    out.emplace_back("equilibrium_radius", pr.a);
    out.emplace_back("equilibrium_radius_analytic", k.a0);
    out.emplace_back("equilibrium_radius_error", std::fabs(pr.a - k.a0) / k.a0);
  }
};

/// Particle 0 driven parallel to its nearest wall at fixed overlap: the tangential force must
/// saturate at μ|F_ne + 2F_c|.
class SlidingProbe : public ValidationProbe {
 public:
  explicit SlidingProbe(DemSolver& s) {
    const std::size_t a = slot_of(s.particles(), 0);
    s.set_wall_probe(0, nearest_wall(s, a));
  }
  void update(const DemSolver& s) override {
    if (!s.wall_probe_active()) return;
    const auto& o = s.wall_probe();
    max_Ft_ = std::max(max_Ft_, o.F_t);
    F_ne_ = o.F_ne;
    a_ = o.a;
  }
  void results(const DemSolver& s, scene::NamedValues& out) const override {
    const auto& c = s.config();
    const ParticleStore& p = s.particles();
    const std::size_t a = slot_of(p, 0);
    const Real Fc = c.choice.wall_jkr ? 3 * kPi * c.wall.gamma * p.r[a] : 0.0;
    const Real Fcrit = c.wall.mu * std::fabs(F_ne_ + 2 * Fc);
    out.emplace_back("normal_force", F_ne_);
    out.emplace_back("max_tangential_force", max_Ft_);
    out.emplace_back("coulomb_limit", Fcrit);
    out.emplace_back("sliding_force_error", Fcrit > 0 ? std::fabs(max_Ft_ - Fcrit) / Fcrit : 1.0);
  }

 private:
  Real max_Ft_ = 0, F_ne_ = 0, a_ = 0;
};

/// Freeze wall: every frozen particle must stay exactly where it froze.
class FreezeProbe : public ValidationProbe {
 public:
  void update(const DemSolver& s) override {
    const ParticleStore& p = s.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!(p.flags[i] & kFrozen)) continue;
      auto it = where_.find(p.id[i]);
      if (it == where_.end()) {
        where_[p.id[i]] = pos(p, i);
        continue;
      }
      const V3 d = pos(p, i) - it->second;
      const Real v = norm(vel(p, i));
      max_disp_ = std::max({max_disp_, norm(d), v});
    }
  }
  void results(const DemSolver& s, scene::NamedValues& out) const override {
    out.emplace_back("frozen_count", static_cast<double>(where_.size()));
    out.emplace_back("frozen_max_displacement", max_disp_);
    const ParticleStore& p = s.particles();
    const std::size_t b = slot_of(p, 1);
    if (b != static_cast<std::size_t>(-1)) out.emplace_back("particle1_speed", norm(vel(p, b)));
  }

 private:
  std::map<std::int64_t, V3> where_;
  Real max_disp_ = 0;
};

}  // namespace

std::shared_ptr<ValidationProbe> make_probe(const std::string& vcase, DemSolver& s, Real e) {
  if (vcase == "collision") return std::make_shared<CollisionProbe>(s, false, e);
  if (vcase == "wall_collision") return std::make_shared<CollisionProbe>(s, true, e);
  if (vcase == "pulloff") return std::make_shared<PulloffProbe>();
  if (vcase == "equilibrium") return std::make_shared<EquilibriumProbe>();
  if (vcase == "sliding") return std::make_shared<SlidingProbe>(s);
  if (vcase == "freeze") return std::make_shared<FreezeProbe>();
  return nullptr;
}

}  // namespace lbdem::dem
