// The particle module: deck → DemConfig, initial fill, time step, output, report.
#include "lbdem/dem/dem_module.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "dem_probe.hpp"
#include "lbdem/core/error.hpp"
#include "lbdem/core/stop.hpp"
#include "lbdem/dem/counter_rng.hpp"
#include "lbdem/dem/particle_module.hpp"
#include "lbdem/io/state.hpp"
#include "lbdem/io/vtk_writers.hpp"
#include "lbdem/scene/deck.hpp"

namespace lbdem::dem {

namespace {

std::array<Real, 3> vec3_key(const scene::Deck& d, const std::string& key) {
  const auto& v = d.reals(key);
  return {v[0], v.size() > 1 ? v[1] : 0.0, v.size() > 2 ? v[2] : 0.0};
}

}  // namespace

ParticleModule::ParticleModule(const scene::Deck& d, const scene::Geometry& g) : geom_(g) {
  const int dim = g.dimension;
  cfg_.dimension = dim;
  cfg_.lo = g.lo;
  cfg_.hi = g.hi;
  cfg_.periodic = g.periodic;
  if (dim == 2) cfg_.hi[2] = cfg_.lo[2] = 0;
  // Walls: flat walls on every wall axis; the pipe's cylinder; open x ends otherwise.
  for (int a = 0; a < dim; ++a)
    if (g.wall_on(a)) {
      cfg_.walls.push_back(Wall{Wall::Kind::kPlane, a, g.lo[a], +1.0, 0, 0, 0});
      cfg_.walls.push_back(Wall{Wall::Kind::kPlane, a, g.hi[a], -1.0, 0, 0, 0});
    }
  if (g.shape == scene::Shape::kPipe) {
    Wall w;
    w.kind = Wall::Kind::kCylinder;
    w.yc = g.axis_yz[0], w.zc = g.axis_yz[1], w.radius = g.radius;
    cfg_.walls.push_back(w);
  }
  cfg_.remove_outside_x = !g.periodic[0] && !g.wall_on(0);

  // Material (physics.md §4.1, §4.6).
  diameter_ = d.real("particles.diameter");
  polydispersity_ = d.real("particles.polydispersity");
  density_ = d.real("particles.density");
  poisson_ = d.real("particles.poisson_ratio");
  const Real nu = poisson_;
  if (d.given("particles.youngs_modulus") && d.has_value("particles.effective_modulus"))
    d.fail("particles.effective_modulus", "give youngs_modulus or effective_modulus, not both");
  if (d.has_value("particles.effective_modulus"))
    youngs_ = 2 * d.real("particles.effective_modulus") * (1 - nu * nu);
  else
    youngs_ = d.has_value("particles.youngs_modulus") ? d.real("particles.youngs_modulus")
                                                      : 2 * 6.5e6 * (1 - nu * nu);
  const Real G = youngs_ / (2 * (1 + nu));
  const Real gamma = d.real("particles.surface_energy");
  surface_energy_ = gamma;
  restitution_ = d.real("particles.restitution");
  std::string normal = d.has_value("particles.contact.normal")
                           ? d.string("particles.contact.normal")
                           : (gamma > 0 ? "jkr" : "hertz");
  if (normal == "jkr" && gamma <= 0)
    d.fail("particles.contact.normal",
           "jkr needs particles.surface_energy > 0; set it or use normal = \"hertz\"");
  const bool sjkr = normal == "sjkr";
  if (sjkr && gamma <= 0 && !d.has_value("particles.contact.cohesion_energy_density"))
    d.fail("particles.contact.normal",
           "sjkr needs particles.contact.cohesion_energy_density or particles.surface_energy > 0 "
           "(mapped to the k of the same largest pull)");
  for (const char* key :
       {"particles.contact.cohesion_energy_density", "particles.walls.cohesion_energy_density"})
    if (!sjkr && d.given(key))
      d.fail(key, fmt::format("applies to particles.contact.normal = \"sjkr\" only (normal is "
                              "\"{}\")",
                              normal));
  ContactChoice& c = cfg_.choice;
  c.jkr = normal == "jkr";
  c.damping = d.string("particles.contact.damping") == "tsuji" && restitution_ < 1;
  c.tangential = d.string("particles.contact.tangential") == "mindlin";
  c.rolling = d.string("particles.contact.rolling") == "dominik_tielens";
  c.twisting = d.string("particles.contact.twisting") == "marshall";
  if (c.rolling && !c.jkr)
    d.fail("particles.contact.rolling",
           "dominik_tielens rolling needs the JKR normal model (k_R = 4F_c(a/a0)^1.5)");
  const Real gamma_w = d.boolean("particles.walls.adhesion")
                           ? (d.has_value("particles.walls.surface_energy")
                                  ? d.real("particles.walls.surface_energy")
                                  : gamma)
                           : 0.0;
  c.wall_jkr = gamma_w > 0 && !sjkr;  // the walls take the pairs' law: SJKR walls below
  contact::ContactMaterial base;
  // Tsuji's α(e) is defined with the particle mass m = 2m* of an equal-sphere pair: the source
  // (LAMMPS gran_sub_mod_damping.cpp, "multiply sqrt(2) for effective mass convention (as in
  // Tsuji 1992)") uses η = √2 α sqrt(m* k_N); physics.md §4.4 writes α sqrt(m* k_N). We follow
  // the source for pairs and walls alike (the e(α) relation is universal in the dimensionless
  // damping η/sqrt(m* k); tests/validation measure e for both).
  base.alpha = c.damping ? contact::tsuji_alpha(restitution_) : 0.0;
  base.mu = d.real("particles.friction");
  base.xi_r_crit = d.real("particles.rolling_displacement");
  base.twist_cap = d.real("particles.twisting_cap");
  base.break_ratio =
      d.string("particles.contact.break_rule") == "lammps" ? contact::kJkrLoadPulloffRatio : -1.0;
  base.locate = d.boolean("particles.contact.locate_events");
  base.predict = d.string("particles.contact.damping_velocity") == "predicted";
  cfg_.pair = base;
  cfg_.pair.E = youngs_ / (2 * (1 - nu * nu));
  cfg_.pair.G = G / (2 * (2 - nu));
  cfg_.pair.gamma = c.jkr ? gamma : 0.0;
  cfg_.pair.alpha = std::sqrt(2.0) * base.alpha;
  cfg_.wall = base;
  cfg_.wall.E = youngs_ / (1 - nu * nu);  // rigid wall
  cfg_.wall.G = G / (2 - nu);
  cfg_.wall.gamma = c.wall_jkr ? gamma_w : 0.0;
  cfg_.wall.alpha = std::sqrt(2.0) * base.alpha;
  if (sjkr) {
    // The cohesion energy density of the same largest pull as JKR's F_c, for the mean pair
    // (R* = d/4) and against a wall (R* = d/2, the wall's E*), unless given.
    cfg_.pair.k_coh = d.has_value("particles.contact.cohesion_energy_density")
                          ? d.real("particles.contact.cohesion_energy_density")
                          : contact::sjkr_k_matching_pulloff(0.25 * diameter_, cfg_.pair.E, gamma);
    cfg_.wall.k_coh = !d.boolean("particles.walls.adhesion") ? 0.0
                      : d.has_value("particles.walls.cohesion_energy_density")
                          ? d.real("particles.walls.cohesion_energy_density")
                          : contact::sjkr_k_matching_pulloff(0.5 * diameter_, cfg_.wall.E, gamma_w);
  }
  cfg_.freeze_walls = d.boolean("particles.walls.freeze");
  const auto gv = vec3_key(d, "particles.gravity");
  cfg_.gravity = V3{gv[0], gv[1], dim == 3 ? gv[2] : 0.0};

  // Initial particles.
  init_.mode = d.string("particles.init.mode");
  // An injection run fills the channel from the inlet: no initial particles unless asked for.
  if (d.has("particles.inject") && !d.given("particles.init.mode")) init_.mode = "none";
  init_.solid_fraction = d.real("particles.init.solid_fraction");
  init_.count = d.has_value("particles.init.count") ? d.integer("particles.init.count") : -1;
  init_.region_lo = cfg_.lo, init_.region_hi = cfg_.hi;
  if (d.has_value("particles.init.region_lo"))
    init_.region_lo = vec3_key(d, "particles.init.region_lo");
  if (d.has_value("particles.init.region_hi"))
    init_.region_hi = vec3_key(d, "particles.init.region_hi");
  init_.velocity_rms = d.real("particles.init.velocity_rms");
  init_.frozen = d.boolean("particles.init.frozen");
  init_.mean_velocity = vec3_key(d, "particles.init.mean_velocity");
  init_.zero_momentum = d.boolean("particles.init.zero_momentum");
  init_.max_attempts = d.integer("particles.init.max_attempts");
  init_.seed = static_cast<std::uint64_t>(d.integer("simulation.seed"));
  Real r_max = 0.5 * diameter_ * (1 + polydispersity_);
  Real r_min = 0.5 * diameter_ * (1 - polydispersity_);
  Real v_list = 0;
  if (init_.mode == "list") {
    if (!d.has_value("particles.init.positions"))
      d.fail("particles.init.positions",
             "mode = \"list\" needs positions (x, y[, z] per particle)");
    const auto& pos = d.reals("particles.init.positions");
    if (pos.size() % static_cast<std::size_t>(dim) != 0)
      d.fail("particles.init.positions",
             fmt::format("{} values is not a multiple of the dimension {}", pos.size(), dim));
    const std::size_t n = pos.size() / static_cast<std::size_t>(dim);
    auto check_len = [&](const char* key, std::size_t per) {
      if (d.has_value(key) && d.reals(key).size() != n * per)
        d.fail(key,
               fmt::format("has {} values; {} particles need {}", d.reals(key).size(), n, n * per));
    };
    check_len("particles.init.velocities", static_cast<std::size_t>(dim));
    check_len("particles.init.radii", 1);
    if (d.has_value("particles.init.motion") && d.strings("particles.init.motion").size() != n)
      d.fail("particles.init.motion", fmt::format("needs one entry per particle ({})", n));
    r_max = 0, r_min = 1e300;
    const std::vector<double>* vel =
        d.has_value("particles.init.velocities") ? &d.reals("particles.init.velocities") : nullptr;
    const std::vector<double>* radii =
        d.has_value("particles.init.radii") ? &d.reals("particles.init.radii") : nullptr;
    const std::vector<std::string>* motion =
        d.has_value("particles.init.motion") ? &d.strings("particles.init.motion") : nullptr;
    init_.list.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      InitialParticle p{};
      for (int a = 0; a < dim; ++a) p.x[a] = pos[i * dim + a];
      if (vel)
        for (int a = 0; a < dim; ++a) p.v[a] = (*vel)[i * dim + a];
      p.r = radii ? (*radii)[i] : 0.5 * diameter_;
      if (motion) {
        const auto& m = (*motion)[i];
        p.flags = m == "frozen" ? kFrozen : m == "driven" ? kDriven : 0;
      }
      if (!g.inside(p.x[0], p.x[1], p.x[2]))
        d.fail("particles.init.positions",
               fmt::format("particle {} at ({:g}, {:g}, {:g}) m is outside the domain", i, p.x[0],
                           p.x[1], p.x[2]));
      r_max = std::max(r_max, p.r), r_min = std::min(r_min, p.r);
      v_list = std::max(v_list, std::sqrt(p.v[0] * p.v[0] + p.v[1] * p.v[1] + p.v[2] * p.v[2]));
      init_.list.push_back(p);
    }
    if (!d.boolean("particles.init.allow_overlap")) {
      // Overlap check on a hashed grid of cell 2 r_max (O(N), not O(N²)): the first particle i
      // that overlaps an earlier one, with the lowest such j, as a pairwise scan would name.
      const Real cell = std::max<Real>(2 * r_max, 1e-300);
      auto coord = [&](Real x) { return static_cast<std::int64_t>(std::floor(x / cell)); };
      auto key = [](std::int64_t a, std::int64_t b, std::int64_t c) {
        return static_cast<std::uint64_t>(a) * 0x9E3779B97F4A7C15ULL ^
               static_cast<std::uint64_t>(b) * 0xC2B2AE3D27D4EB4FULL ^
               static_cast<std::uint64_t>(c) * 0x165667B19E3779F9ULL;
      };
      std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
      grid.reserve(n);
      for (std::size_t i = 0; i < n; ++i) {
        const auto& p = init_.list[i];
        const std::int64_t c[3] = {coord(p.x[0]), coord(p.x[1]), coord(p.x[2])};
        std::size_t first = n;
        for (std::int64_t ox = -1; ox <= 1; ++ox)
          for (std::int64_t oy = -1; oy <= 1; ++oy)
            for (std::int64_t oz = (dim == 3 ? -1 : 0); oz <= (dim == 3 ? 1 : 0); ++oz) {
              const auto it = grid.find(key(c[0] + ox, c[1] + oy, c[2] + oz));
              if (it == grid.end()) continue;
              for (const std::uint32_t j : it->second) {
                const auto& q = init_.list[j];
                const Real dx = p.x[0] - q.x[0], dy = p.x[1] - q.x[1], dz = p.x[2] - q.x[2];
                if (dx * dx + dy * dy + dz * dz < (p.r + q.r) * (p.r + q.r))
                  first = std::min<std::size_t>(first, j);
              }
            }
        if (first < n) {
          const auto& q = init_.list[first];
          const Real dx = p.x[0] - q.x[0], dy = p.x[1] - q.x[1], dz = p.x[2] - q.x[2];
          const Real dist = std::sqrt(dx * dx + dy * dy + dz * dz);
          d.fail("particles.init.positions",
                 fmt::format("particles {} and {} overlap by {:g} m (distance {:g} m < r_i + "
                             "r_j = {:g} m); initial particles must not overlap",
                             first, i, p.r + q.r - dist, dist, p.r + q.r));
        }
        grid[key(c[0], c[1], c[2])].push_back(static_cast<std::uint32_t>(i));
      }
    }
    if (n == 0) r_min = r_max = 0.5 * diameter_;
  }
  cfg_.max_radius = r_max;
  cfg_.skin =
      d.has_value("particles.neighbor.skin") ? d.real("particles.neighbor.skin") : 0.2 * r_max;

  // Time step (physics.md §4.7).
  const auto mv = init_.mean_velocity;
  const Real vmean = std::sqrt(mv[0] * mv[0] + mv[1] * mv[1] + mv[2] * mv[2]);
  const Real gmag = std::sqrt(dot(cfg_.gravity, cfg_.gravity));
  Real Lmax = 0;
  for (int a = 0; a < dim; ++a) Lmax = std::max(Lmax, g.extent(a));
  impact_speed_ = d.has_value("particles.time_step.impact_speed")
                      ? d.real("particles.time_step.impact_speed")
                      : std::max({1e-3, 2 * vmean + 5 * init_.velocity_rms, 2 * v_list,
                                  std::sqrt(2 * gmag * Lmax)});
  TimeStepInputs ti;
  ti.r_min = r_min;
  ti.density = density_;
  ti.youngs = youngs_;
  ti.poisson = nu;
  ti.E_pair = cfg_.pair.E;
  ti.E_wall = cfg_.walls.empty() ? 0.0 : cfg_.wall.E;
  ti.gamma_pair = cfg_.pair.gamma;
  ti.gamma_wall = cfg_.walls.empty() ? 0.0 : cfg_.wall.gamma;
  ti.k_pair = cfg_.pair.k_coh;
  ti.k_wall = cfg_.walls.empty() ? 0.0 : cfg_.wall.k_coh;
  ti.impact_speed = impact_speed_;
  ts_inputs_ = ti;
  criteria_ = time_step_criteria(ti);
  safety_ = d.real("particles.time_step.safety");
  multirate_ = d.boolean("particles.time_step.multirate");
  islands_ = d.boolean("particles.time_step.implicit_aggregates") &&
             !(d.has_value("coupling.mode") && d.string("coupling.mode") == "two_way");
  dt_auto_ = automatic_time_step(criteria_, safety_, &dt_source_);
  auto_source_ = dt_source_;
  allow_unsafe_ = d.boolean("particles.time_step.allow_unsafe");
  cfg_.dt = dt_auto_;
  if (d.has_value("particles.time_step.dt")) {
    dt_given_ = true;
    const Real want = d.real("particles.time_step.dt");
    const Real bound = automatic_time_step(criteria_, 1.0, nullptr);
    if (want > bound * (1 + 1e-12)) {
      const std::string msg = fmt::format(
          "dt = {:g} s exceeds the stability bound {:g} s (set by {}); lower it, or set "
          "particles.time_step.allow_unsafe = true to run anyway",
          want, bound, dt_source_);
      if (!allow_unsafe_)
        diagnostics_.push_back({Diagnostic::Level::kRefuse, "particles.time_step.dt", msg});
      else
        diagnostics_.push_back({Diagnostic::Level::kWarning, "particles.time_step.dt",
                                "UNSAFE: " + msg + " (allow_unsafe is set)"});
    }
    cfg_.dt = want;
    dt_source_ = "deck (particles.time_step.dt)";
  }
  // A bed whose every particle is frozen has nothing to integrate or resolve in time: no
  // sub-steps (the loop then takes one particle step per fluid step; the drag impulse on
  // frozen particles, K u Δt, is exact for any step).
  all_frozen_ = init_.frozen;
  if (init_.mode == "list" && d.has_value("particles.init.motion")) {
    all_frozen_ = true;
    for (const auto& m : d.strings("particles.init.motion"))
      all_frozen_ = all_frozen_ && m == "frozen";
  }
  if (all_frozen_ && !dt_given_) {
    cfg_.dt = dt_auto_ = std::numeric_limits<Real>::max();
    dt_source_ = auto_source_ = "every particle frozen: no sub-steps";
  }
  vcase_ = d.has("particles.validation") ? d.string("particles.validation.case") : "none";
  if (d.has("particles.inject")) read_inject(d);
  if (vcase_ != "none" && init_.mode != "list")
    d.fail("particles.validation.case", "validation cases need particles.init.mode = \"list\"");
  if (vcase_ != "none") {  // the probes measure particles 0 (and 1): they must exist
    const bool wall = vcase_ == "wall_collision" || vcase_ == "sliding";
    const std::size_t need = vcase_ == "freeze" ? 0 : wall ? 1 : 2;
    const std::size_t n =
        d.reals("particles.init.positions").size() / static_cast<std::size_t>(dim);
    if (n < need)
      d.fail("particles.init.positions",
             fmt::format("validation case {} needs {} particle(s) in the list; it has {}", vcase_,
                         need, n));
  }
  try {
    // Construct the neighbour grid now so that impossible settings fail at `check`.
    NeighborList probe_grid;
    Real dc = 0;
    if (cfg_.choice.jkr)
      dc = contact::jkr_constants(0.5 * r_max, cfg_.pair.E, cfg_.pair.gamma).delta_c;
    DemConfig tmp = cfg_;
    (void)tmp;
    probe_grid.configure(dim, cfg_.lo, cfg_.hi, cfg_.periodic, 2 * r_max + dc + cfg_.skin);
  } catch (const std::invalid_argument& e) {
    d.fail("geometry.length", e.what());
  }
}

void ParticleModule::read_inject(const scene::Deck& d) {
  if (!cfg_.remove_outside_x)
    d.fail("particles.inject",
           fmt::format("injection needs an open inlet and outlet along x: geometry.shape = "
                       "\"{}\"{} has none (use a channel, duct or pipe, not periodic in x, with "
                       "[fluid.inlet])",
                       scene::to_string(geom_.shape), geom_.periodic[0] ? " periodic in x" : ""));
  InjectSpec sp;
  sp.solid_fraction = d.real("particles.inject.solid_fraction");
  sp.rate = d.has_value("particles.inject.rate") ? d.real("particles.inject.rate") : -1.0;
  sp.flux_weighted = d.string("particles.inject.sampling") == "flux";
  sp.slab = d.has_value("particles.inject.slab") ? d.real("particles.inject.slab") : diameter_;
  sp.start = d.real("particles.inject.start");
  sp.max_attempts = d.integer("particles.inject.max_attempts");
  sp.diameter = diameter_;
  sp.polydispersity = polydispersity_;
  sp.density = density_;
  sp.seed = static_cast<std::uint64_t>(d.integer("simulation.seed"));
  const bool has_v = d.has_value("particles.inject.velocity");
  if (has_v && d.has("coupling"))
    d.fail("particles.inject.velocity",
           "is for decks without a fluid: with a [coupling] an injected particle gets the local "
           "fluid velocity; remove the key");
  if (!has_v && !d.has("fluid"))
    d.fail("particles.inject",
           "a deck without a fluid needs particles.inject.velocity (m/s): the velocity of the "
           "injected particles, whose x component sets the flow rate Q = u_x × section and so "
           "the rate φ Q / V_p");
  const Real slab_max = 0.5 * geom_.length() - diameter_ * (1 + polydispersity_);
  if (sp.slab > slab_max)
    d.fail("particles.inject.slab",
           fmt::format("slab = {:g} m is thicker than half the channel less a diameter ({:g} "
                       "m); make it thinner",
                       sp.slab, slab_max));
  injector_ = std::make_unique<Injector>(sp, geom_);
  if (has_v) {
    const auto v = vec3_key(d, "particles.inject.velocity");
    if (v[0] <= 0 && sp.rate <= 0)
      d.fail("particles.inject.velocity",
             fmt::format("u_x = {:g} m/s carries nothing through the inlet: the mean-flux rate "
                         "would be {:g}; give u_x > 0 or particles.inject.rate",
                         v[0], 0.0));
    const int dim = geom_.dimension;
    injector_->set_flow([v, dim](const double*, double* u) {
      u[0] = v[0], u[1] = v[1], u[2] = dim == 3 ? v[2] : 0.0;
    });
  }
}

void ParticleModule::set_inlet_flow(InletFlow f) {
  if (injector_) injector_->set_flow(std::move(f));
}

void ParticleModule::pre_step() {
  if (!injector_) return;
  if (injector_->inject(solver_->particles(), solver_->time()) > 0) solver_->request_rebuild();
}

void ParticleModule::generate(std::vector<InitialParticle>& out) const {
  const int dim = cfg_.dimension;
  out.clear();
  if (init_.mode == "none") return;
  if (init_.mode == "list") {
    out = init_.list;
    return;
  }
  const std::uint64_t seed = init_.seed;
  const Real d = diameter_, p = polydispersity_;
  auto radius_of = [&](std::size_t k) {
    return p > 0 ? 0.5 * d * (1 + p * (2 * counter_uniform(seed, 11, k) - 1)) : 0.5 * d;
  };
  std::array<Real, 3> lo = init_.region_lo, hi = init_.region_hi;
  if (dim == 2) lo[2] = hi[2] = 0;
  auto fits = [&](const Real* x, Real r) {
    for (int a = 0; a < dim; ++a) {
      if (cfg_.periodic[a]) continue;
      if (x[a] - r < cfg_.lo[a] && geom_.wall_on(a)) return false;
      if (x[a] + r > cfg_.hi[a] && geom_.wall_on(a)) return false;
    }
    if (geom_.shape == scene::Shape::kPipe) {
      const Real dy = x[1] - geom_.axis_yz[0], dz = x[2] - geom_.axis_yz[1];
      if (std::sqrt(dy * dy + dz * dz) + r > geom_.radius) return false;
    }
    return geom_.inside(x[0], x[1], x[2]);
  };
  if (init_.mode == "lattice") {
    // Simple cubic (2D square) lattice with spacing from the solid fraction.
    const Real phi = init_.solid_fraction;
    const Real a = dim == 3 ? d * std::cbrt(kPi / (6 * phi)) : d * std::sqrt(kPi / (4 * phi));
    std::array<long, 3> n{1, 1, 1};
    for (int k = 0; k < dim; ++k)
      n[k] = std::max(0L, static_cast<long>(std::floor((hi[k] - lo[k]) / a + 1e-6)));
    std::size_t idx = 0;
    for (long kz = 0; kz < n[2]; ++kz)
      for (long ky = 0; ky < n[1]; ++ky)
        for (long kx = 0; kx < n[0]; ++kx) {
          InitialParticle q{};
          q.x[0] = lo[0] + (kx + 0.5) * a;
          q.x[1] = lo[1] + (ky + 0.5) * a;
          q.x[2] = dim == 3 ? lo[2] + (kz + 0.5) * a : 0.0;
          q.r = radius_of(idx);
          if (2 * q.r > a)
            throw DeckError("particles.init.solid_fraction", "deck",
                            "lattice spacing is smaller than the largest diameter; "
                            "lower solid_fraction or polydispersity");
          if (!fits(q.x, q.r)) continue;
          if (init_.count >= 0 && static_cast<long long>(out.size()) >= init_.count) break;
          out.push_back(q);
          ++idx;
        }
  } else {  // random, non-overlapping: counter-based RNG keyed by (seed, particle, attempt)
    Real vol = 1;
    for (int k = 0; k < dim; ++k) vol *= hi[k] - lo[k];
    if (geom_.shape == scene::Shape::kPipe && dim == 3) {
      // the solid fraction is of the fluid volume: the part of the fill region inside the
      // cylinder (midpoint rule on a 256² grid of the y-z section)
      const int m = 256;
      long inside = 0;
      for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b)
          inside += geom_.inside(lo[0], lo[1] + (a + 0.5) * (hi[1] - lo[1]) / m,
                                 lo[2] + (b + 0.5) * (hi[2] - lo[2]) / m);
      vol *= static_cast<Real>(inside) / (static_cast<Real>(m) * m);
    }
    const Real vp = dim == 3 ? kPi / 6 * d * d * d : kPi / 4 * d * d;
    const long long n = init_.count >= 0
                            ? init_.count
                            : static_cast<long long>(std::floor(init_.solid_fraction * vol / vp));
    // Uniform grid of cell ≥ d_max for the overlap check.
    const Real cell = d * (1 + p);
    std::array<long, 3> nc{1, 1, 1};
    for (int k = 0; k < dim; ++k) nc[k] = std::max(1L, static_cast<long>((hi[k] - lo[k]) / cell));
    std::vector<std::vector<std::int32_t>> grid(static_cast<std::size_t>(nc[0] * nc[1] * nc[2]));
    auto cell_of = [&](const Real* x, int k) {
      return std::clamp(static_cast<long>((x[k] - lo[k]) / (hi[k] - lo[k]) * nc[k]), 0L, nc[k] - 1);
    };
    for (long long i = 0; i < n; ++i) {
      if (i % 1024 == 0) stop_point("the particles' placement");
      InitialParticle q{};
      q.r = radius_of(static_cast<std::size_t>(i));
      bool placed = false;
      for (long long t = 0; t < init_.max_attempts && !placed; ++t) {
        const std::uint64_t key =
            static_cast<std::uint64_t>(i) * 1000003ULL + static_cast<std::uint64_t>(t);
        for (int k = 0; k < 3; ++k)
          q.x[k] = k < dim ? lo[k] + (hi[k] - lo[k]) * counter_uniform(seed, 21 + k, key) : 0.0;
        if (!fits(q.x, q.r)) continue;
        long c[3] = {cell_of(q.x, 0), cell_of(q.x, 1), dim == 3 ? cell_of(q.x, 2) : 0};
        bool ok = true;
        for (long dz = (dim == 3 ? -1 : 0); dz <= (dim == 3 ? 1 : 0) && ok; ++dz)
          for (long dy = -1; dy <= 1 && ok; ++dy)
            for (long dx = -1; dx <= 1 && ok; ++dx) {
              long e[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
              for (int k = 0; k < 3; ++k) {
                if (cfg_.periodic[k] && k < dim) e[k] = (e[k] + nc[k]) % nc[k];
              }
              if (e[0] < 0 || e[1] < 0 || e[2] < 0 || e[0] >= nc[0] || e[1] >= nc[1] ||
                  e[2] >= nc[2])
                continue;
              for (std::int32_t j :
                   grid[static_cast<std::size_t>(e[0] + nc[0] * (e[1] + nc[1] * e[2]))]) {
                const auto& o = out[static_cast<std::size_t>(j)];
                Real s2 = 0;
                for (int k = 0; k < dim; ++k) {
                  Real dd = q.x[k] - o.x[k];
                  if (cfg_.periodic[k]) {
                    const Real L = cfg_.hi[k] - cfg_.lo[k];
                    dd -= L * std::round(dd / L);
                  }
                  s2 += dd * dd;
                }
                if (s2 < (q.r + o.r) * (q.r + o.r)) ok = false;
              }
            }
        if (!ok) continue;
        grid[static_cast<std::size_t>(c[0] + nc[0] * (c[1] + nc[1] * c[2]))].push_back(
            static_cast<std::int32_t>(out.size()));
        out.push_back(q);
        placed = true;
      }
      if (!placed)
        throw DeckError(init_.count >= 0 ? "particles.init.count" : "particles.init.solid_fraction",
                        "deck",
                        fmt::format("random fill placed only {} of {} particles without overlap; "
                                    "lower the count/solid_fraction or raise max_attempts",
                                    out.size(), n));
    }
  }
  // Velocities: mean + Gaussian (rms per component), exact rms after removing the mean.
  const std::size_t n = out.size();
  if (init_.velocity_rms > 0 && n > 0) {
    Real mean[3] = {0, 0, 0}, ss = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < dim; ++k)
        out[i].v[k] = counter_normal(seed, 31 + k, i), mean[k] += out[i].v[k];
    for (int k = 0; k < dim; ++k) mean[k] /= static_cast<Real>(n);
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < dim; ++k) {
        if (init_.zero_momentum && n > 1) out[i].v[k] -= mean[k];
        ss += out[i].v[k] * out[i].v[k];
      }
    const Real scale = init_.zero_momentum && ss > 0
                           ? init_.velocity_rms / std::sqrt(ss / static_cast<Real>(n * dim))
                           : init_.velocity_rms;
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < dim; ++k) out[i].v[k] *= scale;
  }
  for (auto& q : out)
    for (int k = 0; k < dim; ++k) q.v[k] += init_.mean_velocity[static_cast<std::size_t>(k)];
}

void ParticleModule::initialize() {
  for (const auto& dg : diagnostics_)
    if (dg.level == Diagnostic::Level::kRefuse) throw RefusedError(dg.key + ": " + dg.message);
  std::vector<InitialParticle> ps;
  generate(ps);
  solver_ = std::make_unique<DemSolver>(cfg_);
  if (external_) solver_->set_external_force(external_);
  solver_->set_multirate(multirate_);
  solver_->set_islands(islands_);
  ParticleStore& st = solver_->particles();
  for (auto& q : ps) {
    if (init_.frozen) q.flags = static_cast<std::uint8_t>(q.flags | kFrozen);
    if (q.flags & kFrozen) q.v[0] = q.v[1] = q.v[2] = 0;  // frozen particles never move
  }
  for (std::size_t i = 0; i < ps.size(); ++i)
    st.add(static_cast<std::int64_t>(i), ps[i].x[0], ps[i].x[1], ps[i].x[2], ps[i].v[0], ps[i].v[1],
           cfg_.dimension == 3 ? ps[i].v[2] : 0.0, ps[i].r, density_, ps[i].flags);
  if (vcase_ != "none") probe_ = make_probe(vcase_, *solver_, restitution_);
  if (injector_ && !injector_->has_flow())
    throw std::logic_error("particles: [particles.inject] has no inlet flow (no coupling set it)");
  solver_->initialize();
  ke0_ = solver_->stats().kinetic_energy;
  if (probe_) probe_->update(*solver_);
}

void ParticleModule::set_external_force(std::shared_ptr<ExternalForce> f) {
  external_ = f;
  if (solver_) solver_->set_external_force(f);
  const Real tau = f ? f->relaxation_time() : 0.0;
  ts_inputs_.drag_time = std::isfinite(tau) && tau > 0 ? tau : 0.0;
  criteria_ = time_step_criteria(ts_inputs_);
  if (!all_frozen_) dt_auto_ = automatic_time_step(criteria_, safety_, &auto_source_);
  if (!dt_given_) dt_source_ = auto_source_;
  if (!dt_given_) set_dt(dt_auto_);
}

void ParticleModule::set_dt(double dt_s) {
  cfg_.dt = dt_s;
  if (solver_) solver_->set_dt(dt_s);
}

void ParticleModule::step() {
  solver_->step();
  if (probe_) probe_->update(*solver_);
}

void ParticleModule::substeps(long count) {
  if (probe_) {  // a validation probe watches every step
    for (long k = 0; k < count; ++k) step();
    return;
  }
  solver_->advance(count);
}

std::vector<std::string> ParticleModule::write_frame(const std::filesystem::path& dir, long frame) {
  const ParticleStore& p = solver_->particles();
  const std::size_t n = p.size();
  std::vector<double> xyz(3 * n);
  auto array = [](const char* nm, int comps) {
    io::DataArray a;
    a.name = nm;
    a.components = comps;
    return a;
  };
  io::DataArray vel = array("velocity", 3), omega = array("angular_velocity", 3),
                rad = array("radius", 1), id = array("id", 1), nc = array("contacts", 1),
                fr = array("frozen", 1), ag = array("aggregate", 1);
  vel.f64.resize(3 * n), omega.f64.resize(3 * n), rad.f64.resize(n), id.i64.resize(n);
  fr.i32.resize(n);
  const auto contacts = solver_->contacts_per_particle();
  const auto labels = solver_->aggregate_labels();
  for (std::size_t i = 0; i < n; ++i) {
    xyz[3 * i] = p.x[i], xyz[3 * i + 1] = p.y[i], xyz[3 * i + 2] = p.z[i];
    vel.f64[3 * i] = p.vx[i], vel.f64[3 * i + 1] = p.vy[i], vel.f64[3 * i + 2] = p.vz[i];
    omega.f64[3 * i] = p.wx[i], omega.f64[3 * i + 1] = p.wy[i], omega.f64[3 * i + 2] = p.wz[i];
    rad.f64[i] = p.r[i];
    id.i64[i] = p.id[i];
    fr.i32[i] = (p.flags[i] & kFrozen) ? 1 : 0;
  }
  nc.i32 = contacts;
  ag.i32 = labels;
  std::vector<io::DataArray> arrays{vel, omega, rad, id, nc, fr, ag};
  for (const FrameField& f : frame_fields_) {
    io::DataArray a;
    f(p, a.name, a.components, a.f64);
    arrays.push_back(std::move(a));
  }
  const std::string name = fmt::format("particles_{:06d}.vtp", frame);
  io::write_vtp(dir / name, xyz, arrays);
  return {name};
}

void ParticleModule::series(scene::NamedValues& out) const {
  const DemStats s = solver_->stats();
  out.emplace_back("particles_n", static_cast<double>(solver_->particles().size()));
  out.emplace_back("particles_removed", static_cast<double>(solver_->removed()));
  out.emplace_back("particles_frozen", static_cast<double>(s.frozen));
  out.emplace_back("particles_contacts", static_cast<double>(s.contacts));
  out.emplace_back("particles_wall_contacts", static_cast<double>(s.wall_contacts));
  out.emplace_back("particles_kinetic_energy", s.kinetic_energy);
  out.emplace_back("particles_max_speed", s.max_speed);
  {  // mean velocity of the particles not frozen (a frozen one sits on a wall at v = 0)
    const ParticleStore& p = solver_->particles();
    double v[3] = {0, 0, 0};
    std::size_t n = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.flags[i] & kFrozen) continue;
      v[0] += p.vx[i], v[1] += p.vy[i], v[2] += p.vz[i], ++n;
    }
    for (int a = 0; a < 3; ++a) v[a] = n ? v[a] / double(n) : 0.0;
    out.emplace_back("particles_mean_vx", v[0]);
    out.emplace_back("particles_mean_vy", v[1]);
    out.emplace_back("particles_mean_vz", v[2]);
  }
  if (injector_) {
    out.emplace_back("particles_injected", static_cast<double>(injector_->injected()));
    out.emplace_back("particles_inject_delays", static_cast<double>(injector_->delays()));
  }
}

void ParticleModule::report(Report& r) const {
  const Real nu = poisson_;
  r.add("particle diameter", diameter_, "m");
  r.add("Young's modulus E", youngs_, "Pa");
  r.add("E* particle-particle", cfg_.pair.E, "Pa", "E/(2(1-ν²))");
  r.add("E* particle-wall", cfg_.wall.E, "Pa", "rigid wall: E/(1-ν²)");
  r.add("G* particle-particle", cfg_.pair.G, "Pa", "G/(2(2-ν))");
  (void)nu;
  const Real R = 0.5 * diameter_ * 0.5;
  const Real m = 4.0 / 3.0 * kPi * std::pow(0.5 * diameter_, 3) * density_;
  r.add("particle mass", m, "kg", "sphere (2D too)");
  if (cfg_.choice.jkr) {
    const auto k = contact::jkr_constants(R, cfg_.pair.E, cfg_.pair.gamma);
    const Real xb = cfg_.pair.break_ratio < -0.9 ? std::cbrt(1.0 / 36.0) : std::cbrt(0.25);
    r.add("surface energy γ (per surface)", cfg_.pair.gamma, "J/m²", "work of adhesion w = 2γ");
    r.add("pull-off force F_c", k.F_c, "N", "3πγR*, R* = r/2");
    r.add("zero-load contact radius a0", k.a0, "m");
    r.add("critical overlap δ_c", k.delta_c, "m");
    r.add("equilibrium overlap δ0", k.a0 * k.a0 / (3 * R), "m");
    r.add("sticking velocity V_s (pair)", contact::jkr_sticking_velocity(k, 0.5 * m, xb), "m/s",
          "no damping, physics.md §4.3");
  }
  if (cfg_.pair.k_coh > 0) {
    const Real k = cfg_.pair.k_coh, E = cfg_.pair.E;
    r.add("SJKR cohesion energy density k", k, "J/m³",
          "F = F_Hertz − k·A while overlapping, no hysteresis (docs/dem.md)");
    r.add("SJKR largest pull (pair)", contact::sjkr_max_pull(k, R, E), "N",
          fmt::format("at δ_m = {:.4g} m; JKR's F_c = 3πγR* = {:.4g} N",
                      contact::sjkr_peak_overlap(k, R, E), 3 * kPi * surface_energy_ * R));
    r.add("SJKR zero-load overlap δ_eq", contact::sjkr_equilibrium_overlap(k, R, E), "m");
  }
  if (cfg_.wall.k_coh > 0 && !cfg_.walls.empty()) {
    const Real k = cfg_.wall.k_coh;
    r.add("SJKR k particle-wall", k, "J/m³");
    r.add("SJKR largest pull (wall)", contact::sjkr_max_pull(k, 0.5 * diameter_, cfg_.wall.E), "N",
          "R* = r");
  }
  if (cfg_.choice.wall_jkr && !cfg_.walls.empty()) {
    const auto k = contact::jkr_constants(0.5 * diameter_, cfg_.wall.E, cfg_.wall.gamma);
    r.add("wall pull-off force F_c", k.F_c, "N", "R* = r");
    r.add("sticking velocity V_s (wall)",
          contact::jkr_sticking_velocity(
              k, m, cfg_.wall.break_ratio < -0.9 ? std::cbrt(1.0 / 36.0) : std::cbrt(0.25)),
          "m/s");
  }
  r.add("impact speed for the Hertz criterion", impact_speed_, "m/s");
  for (const auto& c : criteria_)
    r.add("DEM step bound: " + c.name, c.bound(), "s",
          fmt::format("{:g} × {:g} s", c.fraction, c.time));
  r.add("DEM automatic step", dt_auto_, "s",
        fmt::format("safety {:g} × min; set by {}", safety_, auto_source_));
  r.add("DEM step", cfg_.dt, "s", dt_source_);
  const bool islands = islands_ && DemSolver::islands_allowed(cfg_.choice);
  r.add("multi-rate sub-steps", multirate_ ? 1.0 : 0.0, "-",
        multirate_ ? fmt::format("on: free particles fly each loop step in one exact step{} "
                                 "(docs/dem.md)",
                                 islands ? ", adhered aggregates take one implicit step" : "")
                   : "off");
  r.add("Verlet skin", cfg_.skin, "m");
  r.add("walls", static_cast<double>(cfg_.walls.size()), "-",
        cfg_.freeze_walls
            ? "freeze"
            : (cfg_.choice.wall_jkr ? "JKR" : (cfg_.wall.k_coh > 0 ? "SJKR" : "Hertz")));
  if (injector_) report_inject(r);
  for (const auto& dg : diagnostics_) r.diagnostics.push_back(dg);
}

void ParticleModule::report_inject(Report& r) const {
  const Injector& in = *injector_;
  const InjectSpec& sp = in.spec();
  const bool d3 = cfg_.dimension == 3;
  r.add("injection: target solid fraction φ", sp.solid_fraction, "-",
        d3 ? "volume fraction" : "area fraction of the circles");
  if (!in.has_flow()) return;
  const Injector::Rates q = in.compute_rates();
  r.add("injection: flow rate Q through the inlet", q.Q, d3 ? "m³/s" : "m²/s",
        "midpoint rule over the section; at run start from the flow then");
  r.add("injection: rate", q.rate, "1/s",
        sp.rate > 0 ? "deck (particles.inject.rate)" : "φ Q / V_p");
  r.add("injection: mean particle measure V_p", in.mean_measure(), d3 ? "m³" : "m²",
        d3 ? "sphere volume" : "circle area π d²/4");
  r.add("injection: expected steady count φ V / V_p", in.expected_count(), "-");
  r.add("injection: steady count by flux balance", q.steady_count, "-",
        sp.flux_weighted ? "centres ≥ r from the walls: below φV/V_p"
                         : "uniform rule: slow near-wall particles pile up");
  r.add("injection: sampling", sp.flux_weighted ? 1.0 : 0.0, "-",
        sp.flux_weighted ? "flux: cross-stream position with probability ∝ u_x"
                         : "uniform over the section (near-wall pile-up)");
  r.add("injection: slab", sp.slab, "m", "centres at x in [r, r + slab]");
  r.add("injection: start", sp.start, "s");
  if (q.Q <= 0)
    r.refuse("particles.inject",
             fmt::format("the inlet flow rate is {:g}: nothing is carried in; the fluid needs a "
                         "drive along +x ([fluid.inlet])",
                         q.Q));
}

void ParticleModule::check_health(long step) const {
  const ParticleStore& p = solver_->particles();
  const Real vmax = 1e3 * std::max(impact_speed_, 1e-3);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Real v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
    if (!std::isfinite(p.x[i] + p.y[i] + p.z[i] + v2) || v2 > vmax * vmax)
      throw WatchdogError(fmt::format(
          "step {}: particle id {} at ({:g}, {:g}, {:g}) m has speed {:g} m/s (bound {:g}): "
          "lower particles.time_step.dt or safety",
          step, p.id[i], p.x[i], p.y[i], p.z[i], std::sqrt(v2), vmax));
  }
  const Real ov = solver_->max_overlap_ratio();
  if (ov > 0.5)
    throw WatchdogError(
        fmt::format("step {}: particle overlap {:g} radii (bound 0.5): the "
                    "contacts are too soft or the step too large",
                    step, ov));
}

void ParticleModule::results(scene::NamedValues& out) const {
  const DemStats s = solver_->stats();
  out.emplace_back("particles_n", static_cast<double>(solver_->particles().size()));
  out.emplace_back("particles_removed", static_cast<double>(solver_->removed()));
  out.emplace_back("particles_kinetic_energy", s.kinetic_energy);
  out.emplace_back("particles_kinetic_energy_initial", ke0_);
  out.emplace_back("particles_contacts", static_cast<double>(s.contacts));
  out.emplace_back("particles_rebuilds", static_cast<double>(solver_->rebuilds()));
  out.emplace_back("particles_steps", static_cast<double>(solver_->steps()));
  {  // multi-rate (diagnostics of this process: a restarted run counts from its restart)
    const MultirateStats& m = solver_->multirate_stats();
    const double all = m.busy + m.free + m.island;
    out.emplace_back("particles_multirate_windows", static_cast<double>(m.windows));
    out.emplace_back("particles_multirate_free_share", all > 0 ? m.free / all : 0.0);
    out.emplace_back("particles_multirate_island_share", all > 0 ? m.island / all : 0.0);
    out.emplace_back("particles_multirate_island_rejects", static_cast<double>(m.island_rejects));
    out.emplace_back("particles_multirate_island_excess", static_cast<double>(m.island_excess));
  }
  if (probe_) probe_->results(*solver_, out);
  if (injector_) {
    out.emplace_back("particles_injected", static_cast<double>(injector_->injected()));
    out.emplace_back("particles_inject_delays", static_cast<double>(injector_->delays()));
    out.emplace_back("particles_inject_due", injector_->due());
    out.emplace_back("particles_inject_rate", injector_->rate());
    out.emplace_back("particles_inject_flow_rate", injector_->flow_rate());
    out.emplace_back("particles_inject_expected_count", injector_->expected_count());
  }
}

double ParticleModule::memory_bytes() const {
  if (solver_) return static_cast<double>(solver_->memory_bytes());
  // Before initialize(): estimate the count from the fill (≈ 200 B per particle, ≈ 2 listed
  // pairs of ≈ 190 B each).
  double n = static_cast<double>(init_.list.size());
  const int dim = cfg_.dimension;
  double vol = 1;
  for (int k = 0; k < dim; ++k) vol *= init_.region_hi[k] - init_.region_lo[k];
  const double d = diameter_;
  const double vp = dim == 3 ? kPi / 6 * d * d * d : kPi / 4 * d * d;
  if (init_.mode == "lattice" || init_.mode == "random")
    n = init_.count >= 0 ? static_cast<double>(init_.count) : init_.solid_fraction * vol / vp;
  if (injector_) n += injector_->expected_count();  // the steady count of the injection
  return n * (200.0 + 2 * 190.0);
}

void ParticleModule::save(io::State& s) const {
  const std::string prefix = name() + "/";
  solver_->save(s, prefix);
  s.put_scalar(prefix + "kinetic_energy_initial", ke0_);
  if (injector_) injector_->save(s, prefix + "inject/");
}

void ParticleModule::load(const io::State& s) {
  const std::string prefix = name() + "/";
  solver_->load(s, prefix);  // time and store first: the injector continues from them
  ke0_ = s.scalar(prefix + "kinetic_energy_initial");
  if (injector_) injector_->load(s, prefix + "inject/");
}

std::string ParticleModule::progress_note() const {
  if (!solver_) return {};
  return fmt::format("N={}", solver_->particles().size());
}

std::unique_ptr<scene::Module> make_module(const scene::Deck& deck, const scene::Geometry& geom) {
  return std::make_unique<ParticleModule>(deck, geom);
}

}  // namespace lbdem::dem
