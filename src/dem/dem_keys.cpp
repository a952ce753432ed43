// Every [particles] key (docs/deck.md is generated from these doc strings).
#include <string>
#include <vector>

#include "lbdem/dem/dem_module.hpp"
#include "lbdem/scene/deck.hpp"

namespace lbdem::dem {

void declare_keys(scene::Schema& s) {
  s.table("particles",
          "DEM particles: spheres (3D) or spheres whose centres move in the x-y plane (2D: "
          "v_z = ω_x = ω_y = 0, sphere mass, inertia and contact law). SI units.");
  s.real("particles.diameter", "m", "particle diameter (mean diameter when polydisperse)")
      .fallback(10e-6)
      .above(0);
  s.real("particles.polydispersity", "-",
         "relative half-width of the uniform diameter distribution: d in [d(1-p), d(1+p)]")
      .fallback(0.0)
      .range(0, 0.9);
  s.real("particles.density", "kg/m³", "particle density").fallback(2600.0).above(0);
  s.real("particles.youngs_modulus", "Pa",
         "Young's modulus E of the particles; E* = E/(2(1-ν²)) between two particles and "
         "E/(1-ν²) against a rigid wall. Default: E* = 6.5 MPa, the paper's effective modulus")
      .above(0)
      .derived_default("2·6.5e6·(1-ν²) (E* = 6.5 MPa)");
  s.real("particles.effective_modulus", "Pa",
         "particle-particle effective modulus E* instead of youngs_modulus (the paper's E)")
      .above(0);
  s.real("particles.poisson_ratio", "-", "Poisson ratio ν").fallback(0.3).range(0, 0.4999);
  s.real("particles.surface_energy", "J/m²",
         "γ, surface energy per surface (Marshall, LAMMPS convention): pull-off force "
         "F_c = 3πγR*. The work of adhesion is w = 2γ (JKR71 writes w or Δγ). 0: no adhesion")
      .fallback(0.0)
      .at_least(0);
  s.real("particles.restitution", "-",
         "dry restitution coefficient e of the Tsuji normal dashpot (physics.md §4.4); 1: no "
         "damping. With adhesion the measured restitution is lower (adhesive loss adds)")
      .fallback(0.5)
      .above(0)
      .at_most(1);
  s.real("particles.friction", "-", "sliding friction coefficient μ (Coulomb limit μ|F_ne+2F_c|)")
      .fallback(0.3)
      .at_least(0);
  s.real("particles.rolling_displacement", "m",
         "critical rolling displacement ξ_crit of the Dominik-Tielens rolling spring")
      .fallback(1e-9)
      .above(0);
  s.real("particles.twisting_cap", "-",
         "c in the twisting limit M_crit = c·a·μ|F_ne+2F_c|: 2/3 uniform pressure (LAMMPS), "
         "3π/16 = 0.589 Hertzian pressure")
      .fallback(2.0 / 3.0)
      .range(0, 1);
  s.reals("particles.gravity", "m/s²", "body acceleration on every particle (2 or 3 components)")
      .fallback(std::vector<double>{0, 0, 0})
      .length(2, 3);

  s.table("particles.contact", "Contact model slots (physics.md §4.3-4.5).", false);
  s.string("particles.contact.normal",
           "normal force: jkr (Marshall's form of JKR) | hertz | sjkr (LIGGGHTS's simplified JKR: "
           "Hertz − k·A while overlapping, no pull-off hysteresis; docs/dem.md)")
      .choices({"jkr", "hertz", "sjkr"})
      .derived_default("jkr if surface_energy > 0, else hertz");
  s.real("particles.contact.cohesion_energy_density", "J/m³",
         "sjkr: k in F = k·A (LIGGGHTS's cohesionEnergyDensity), A the spheres' intersection "
         "area")
      .at_least(0)
      .derived_default(
          "from surface_energy: the k whose largest pull is JKR's F_c = 3πγR*, "
          "k = (9γE*²/(2π²R*))^(1/3)");
  s.string("particles.contact.damping", "normal/tangential dashpot: tsuji | none")
      .fallback(std::string("tsuji"))
      .choices({"tsuji", "none"});
  s.string("particles.contact.tangential", "sliding: mindlin (spring 8G*a + Coulomb) | none")
      .fallback(std::string("mindlin"))
      .choices({"mindlin", "none"});
  s.string("particles.contact.rolling", "rolling resistance: dominik_tielens (JKR only) | none")
      .fallback(std::string("none"))
      .choices({"dominik_tielens", "none"});
  s.string("particles.contact.twisting", "twisting resistance: marshall | none")
      .fallback(std::string("none"))
      .choices({"marshall", "none"});
  s.string("particles.contact.break_rule",
           "where a JKR contact breaks: marshall (δ = -δ_c) | lammps (δ = -0.4807 δ_c, where "
           "F = -F_c; for cross-checks with LAMMPS)")
      .fallback(std::string("marshall"))
      .choices({"marshall", "lammps"});
  s.boolean("particles.contact.locate_events",
            "JKR: locate contact onset and break inside the DEM step and correct the step's "
            "impulse for the force jump there (docs/dem.md, \"Contact events\"); false: the "
            "plain velocity-Verlet step, as LAMMPS")
      .fallback(true);
  s.string("particles.contact.damping_velocity",
           "velocity of the normal dashpot: predicted (2v^{n+1/2} - v^n, the velocity at the "
           "force's time: second order) | half_step (v^{n+1/2}, first order, as LAMMPS); "
           "docs/dem.md")
      .fallback(std::string("predicted"))
      .choices({"predicted", "half_step"});

  s.table("particles.walls", "Particle-wall contact (rigid walls; same law as particle pairs).",
          false);
  s.boolean("particles.walls.adhesion", "JKR adhesion against walls (false: Hertz walls)")
      .fallback(true);
  s.real("particles.walls.surface_energy", "J/m²", "γ particle-wall (per surface)")
      .at_least(0)
      .derived_default("= particles.surface_energy");
  s.real("particles.walls.cohesion_energy_density", "J/m³",
         "sjkr: k particle-wall (the walls take the pairs' normal law)")
      .at_least(0)
      .derived_default("from walls.surface_energy, as the pairs' (R* = r, the wall's E*)");
  s.boolean("particles.walls.freeze",
            "the paper's freeze wall: a particle that touches a wall stops and stays forever "
            "(still a contact partner)")
      .fallback(false);

  s.table("particles.time_step", "DEM time step (physics.md §4.7).", false);
  s.boolean("particles.time_step.multirate",
            "multi-rate sub-steps (docs/dem.md): within a loop step (a fluid step, or the coupling "
            "interval's fluid steps) a particle with no "
            "partner or wall within reach takes one exact drag flight instead of the contact "
            "sub-steps (same contacts, never a missed one; needs a drag that does not depend on "
            "the slip velocity, e.g. Stokes, else plain sub-steps)")
      .fallback(true);
  s.boolean("particles.time_step.implicit_aggregates",
            "within multi-rate windows, particles held by adhered JKR contacts (normal forces "
            "only: tangential, rolling and twisting \"none\") and out of reach of anything else "
            "take one linearly implicit step per window instead of the contact sub-steps; onset "
            "and break stay at the contact step (docs/dem.md, \"Implicit aggregates\"; off in "
            "two-way coupling)")
      .fallback(true);
  s.real("particles.time_step.safety", "-",
         "factor on min(0.2 T_Rayleigh, t_Hertz/30, T_JKR/30, τ_drag/5)")
      .fallback(1.0)
      .above(0)
      .at_most(1);
  s.real("particles.time_step.impact_speed", "m/s",
         "largest expected impact speed (Hertz collision-time criterion)")
      .above(0)
      .derived_default("max(1 mm/s, 2|mean velocity| + 5 rms, 2 max list speed, sqrt(2|g|L))");
  s.real("particles.time_step.dt", "s",
         "explicit step; larger than the automatic bound is "
         "refused unless allow_unsafe")
      .above(0)
      .derived_default("automatic");
  s.boolean("particles.time_step.allow_unsafe", "accept a dt above the stability bound (warns)")
      .fallback(false);

  s.table("particles.neighbor", "Neighbour search: linked cells + Verlet skin.", false);
  s.real("particles.neighbor.skin", "m", "Verlet skin; rebuild when a particle moved skin/2")
      .above(0)
      .derived_default("0.1 × largest diameter");

  s.table("particles.init", "Initial particles.", false);
  s.string("particles.init.mode",
           "lattice: simple-cubic (2D square) fill at solid_fraction; random: non-overlapping "
           "random fill (count or solid_fraction); list: explicit positions")
      .fallback(std::string("lattice"))
      .choices({"lattice", "random", "list", "none"});
  s.real("particles.init.solid_fraction", "-",
         "volume fraction (2D: area fraction of the circles) of the fill region")
      .fallback(0.1)
      .above(0)
      .below(0.74);
  s.integer("particles.init.count", "-",
            "number of particles (random: required unless "
            "solid_fraction; lattice: upper limit)")
      .at_least(0);
  s.reals("particles.init.region_lo", "m", "lower corner of the fill region")
      .length(2, 3)
      .derived_default("domain");
  s.reals("particles.init.region_hi", "m", "upper corner of the fill region")
      .length(2, 3)
      .derived_default("domain");
  s.real("particles.init.velocity_rms", "m/s", "rms of the Gaussian random velocity, per component")
      .fallback(0.0)
      .at_least(0);
  s.reals("particles.init.mean_velocity", "m/s", "velocity added to every particle")
      .fallback(std::vector<double>{0, 0, 0})
      .length(2, 3);
  s.boolean("particles.init.zero_momentum",
            "remove the mean of the random velocities and rescale to the exact rms")
      .fallback(true);
  s.integer("particles.init.max_attempts", "-", "random fill: tries per particle")
      .fallback(200LL)
      .at_least(1);
  s.reals("particles.init.positions", "m", "list: x, y(, z) of every particle, flattened");
  s.reals("particles.init.velocities", "m/s", "list: velocities, flattened (default zero)");
  s.reals("particles.init.radii", "m", "list: radius of every particle (default diameter/2)")
      .above(0);
  s.boolean("particles.init.allow_overlap",
            "list: accept overlapping initial particles (validation decks that start in "
            "contact); otherwise an overlap is an error")
      .fallback(false);
  s.boolean("particles.init.frozen",
            "freeze every initial particle (a fixed bed: not integrated, still counted in ε and "
            "felt by the fluid); list mode may set it per particle with motion")
      .fallback(false);
  s.strings("particles.init.motion",
            "list: free | frozen | driven (moves at its velocity, ignores forces) per particle")
      .choices({"free", "frozen", "driven"});

  s.table("particles.inject",
          "Particle injection at the inlet x = 0 and removal at the outlet x = length (the "
          "paper's clogging runs; physics.md §1.4, §4.6). Present: injection is on; needs an "
          "open x axis (a channel, duct or pipe, not periodic in x: [fluid.inlet]). Once per "
          "loop step, rate × (time since the last step) is added to a due count and particles "
          "are inserted while one is due: centres in the slab x in [r, r + slab], never "
          "overlapping a particle or a wall (a crowded inlet delays a particle to the next "
          "step; counted in series.csv: particles_inject_delays), with the local fluid "
          "velocity (or velocity without a fluid), radii as the fill (polydispersity), fresh "
          "ids. Positions are counter-based random draws keyed by (simulation.seed, serial "
          "number, attempt). A particle whose centre passes x = length is removed "
          "(particles_removed). With injection, particles.init.mode defaults to none.");
  s.real("particles.inject.solid_fraction", "-",
         "target solid fraction φ: volume fraction (3D), area fraction of the circles (2D). "
         "It sets the mean-flux rate f = φ Q / V_p, Q = ∫ u_x dA over the inlet section (2D: "
         "Q = ∫ u_x dy and V_p = π d²/4; polydisperse: the mean V_p): 6φUR²/d³ for a pipe, "
         "φUH/(πd²/4) for a 2D channel of mean velocity U. Centres stay r from the walls, so "
         "the non-adhesive steady count of the flux rule is below φV/V_p by the share of the "
         "section within r of a wall, ≈ d/H in a 2D channel (lbdem check prints the "
         "flux-balance count)")
      .required()
      .at_least(1e-9)  // below, the rate φQ/V_p is subnormal: no particle in any run
      .below(0.74);
  s.real("particles.inject.rate", "1/s", "injection rate instead of the mean-flux rate")
      .above(0)
      .derived_default("φ Q / V_p, Q by the midpoint rule when injection starts");
  s.string("particles.inject.sampling",
           "cross-stream position of an injected centre: flux (probability proportional to "
           "the local u_x, which keeps the steady concentration uniform) or uniform over the "
           "section (slow near-wall particles pile up: the steady count exceeds φV/V_p)")
      .fallback(std::string("flux"))
      .choices({"flux", "uniform"});
  s.real("particles.inject.slab", "m",
         "thickness of the insertion slab: centres x in [r, r + slab], so an injected particle "
         "lies wholly inside the domain, its rear edge between the inlet plane and slab "
         "downstream of it")
      .above(0)
      .derived_default("particles.diameter");
  s.real("particles.inject.start", "s",
         "injection begins at this simulated time (a coupling develops the flow before the "
         "loop, so 0 is fine)")
      .fallback(0.0)
      .at_least(0);
  s.integer("particles.inject.max_attempts", "-",
            "non-overlapping positions tried per particle per loop step before it is delayed")
      .fallback(50LL)
      .at_least(1);
  s.reals("particles.inject.velocity", "m/s",
          "velocity of an injected particle in a deck without a fluid (2 or 3 components; its "
          "x component is the u_x of the rate and of the flux sampling); with a coupling the "
          "particle gets the local fluid velocity")
      .length(2, 3);

  s.table("particles.validation",
          "Validation measurement for two-body decks (results() in run.json). collision and "
          "pulloff etc. use particles 0 and 1 of the list; wall cases particle 0 and the "
          "nearest wall.");
  s.string("particles.validation.case",
           "collision | wall_collision | pulloff | equilibrium | sliding | freeze | none")
      .fallback(std::string("none"))
      .choices(
          {"collision", "wall_collision", "pulloff", "equilibrium", "sliding", "freeze", "none"});
}

}  // namespace lbdem::dem
