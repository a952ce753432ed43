// The [fluid] and [porosity] deck keys (docs/deck.md is generated from these).
#include "lbdem/fluid/fluid_module.hpp"
#include "lbdem/scene/deck.hpp"

namespace lbdem::fluid {

void declare_keys(scene::Schema& s) {
  s.table("fluid",
          "Lattice Boltzmann fluid (D2Q9 in 2D, D3Q19 in 3D). Its presence switches the fluid on.");
  s.real("fluid.density", "kg/m³", "fluid density ρ_f").fallback(1000.0).above(0);
  s.real("fluid.viscosity", "Pa·s", "dynamic viscosity μ (ν = μ/ρ_f)").fallback(1.0e-3).above(0);
  s.string("fluid.collision",
           "collision operator: trt (two-relaxation-time, recommended) or bgk (single time)")
      .fallback(std::string("trt"))
      .choices({"trt", "bgk"});
  s.real("fluid.trt_magic", "-",
         "TRT magic parameter Λ = (τ⁺−½)(τ⁻−½); 3/16 puts halfway bounce-back walls exactly "
         "midway (exact plane Poiseuille), 1/4 is the most stable, 1/12 the least advective "
         "error")
      .fallback(0.1875)
      .above(0)
      .at_most(10.0);
  s.real("fluid.tau", "-",
         "relaxation time τ (TRT: τ⁺); sets the time step dt = (τ−½)·dx²/(3ν). Must be > 0.5 "
         "(refused otherwise); 0.6–0.8 keeps the compressibility error small")
      .fallback(0.8)
      .above(0)
      .at_most(20.0);
  s.reals("fluid.body_force", "N/m³",
          "body force density (Guo forcing), one component per dimension, e.g. a pressure "
          "gradient −dp/dx along x")
      .length(2, 3);
  s.string("fluid.walls",
           "wall treatment: bounce_back (halfway, staircase on curved walls) or interpolated "
           "(linear Bouzidi on the pipe wall, second order; plane walls are exact either way)")
      .fallback(std::string("bounce_back"))
      .choices({"bounce_back", "interpolated"});
  s.string("fluid.initial",
           "initial state: rest (ρ0, u = 0; open ends: linear pressure), developed (the analytic "
           "fully developed profile of the drive: channel/pipe/duct/Brinkman), taylor_green "
           "(periodic square box, amplitude fluid.initial_velocity)")
      .fallback(std::string("rest"))
      .choices({"rest", "developed", "taylor_green"});
  s.real("fluid.initial_velocity", "m/s", "amplitude U0 of the Taylor–Green vortex")
      .fallback(0.0)
      .at_least(0);
  s.string("fluid.reference",
           "analytic solution that results() compares with: none, poiseuille (plane channel), "
           "hagen_poiseuille (pipe), duct (series solution), brinkman (porous channel), "
           "taylor_green; auto picks the one that matches the geometry and drive")
      .fallback(std::string("auto"))
      .choices(
          {"auto", "none", "poiseuille", "hagen_poiseuille", "duct", "brinkman", "taylor_green"});
  s.string("fluid.precision",
           "population storage: double, or single (float, stored as f − w_i; halves memory "
           "traffic; see docs/validation.md for its error)")
      .fallback(std::string("double"))
      .choices({"double", "single"});
  s.real("fluid.watchdog_density", "-",
         "watchdog: stop when |ρ/ρ_f − 1| exceeds this anywhere (or on NaN/Inf)")
      .fallback(0.1)
      .above(0);
  s.real("fluid.watchdog_mach", "-",
         "watchdog: stop when the local lattice Mach number |u|/c_s exceeds this")
      .fallback(0.5)
      .above(0);
  s.boolean("fluid.streaming_stores",
            "use non-temporal stores in the in-place step of the sweep (its writes are aligned; "
            "the pushing step writes one cell off the cache lines); off for debugging")
      .fallback(true);

  s.table("fluid.inlet",
          "Velocity inlet at x = 0 and pressure outlet at x = length (non-equilibrium "
          "extrapolation, Guo et al. 2002). Present: the x ends are open (geometry must not "
          "be periodic in x).");
  s.real("fluid.inlet.velocity", "m/s", "mean inlet velocity Ū (volume flux / area)")
      .required()
      .at_least(0);
  s.string("fluid.inlet.profile",
           "inlet profile: developed (parabolic / Hagen–Poiseuille / duct series with mean Ū) "
           "or uniform (plug, u = Ū)")
      .fallback(std::string("developed"))
      .choices({"developed", "uniform"});
  s.table("fluid.outlet", "Pressure outlet at x = length (used with [fluid.inlet]).", false);
  s.real("fluid.outlet.pressure", "Pa", "outlet gauge pressure (relative to ρ_f c_s²)")
      .fallback(0.0);

  s.table("porosity",
          "Volume-averaged (porous) fluid, Guo–Zhao 2002 (physics.md §3.2): a fluid fraction "
          "ε in the equilibrium and the forcing, with Darcy and Forchheimer resistance treated "
          "implicitly. Absent: no ε array, plain kernel.");
  s.real("porosity.fraction", "-", "fluid fraction ε of the porous region")
      .required()
      .range(0.05, 1.0);
  s.real("porosity.permeability", "m²",
         "Darcy permeability K; if absent it is derived from grain_diameter by Ergun, "
         "K = ε³d²/(150(1−ε)²)")
      .above(0);
  s.real("porosity.grain_diameter", "m", "grain (particle) diameter d for the Ergun closure")
      .above(0);
  s.real("porosity.forchheimer", "-",
         "Forchheimer coefficient F_ε of the quadratic resistance εF_ε/√K |u|u")
      .at_least(0)
      .derived_default("Ergun 1.75/sqrt(150 ε³) when grain_diameter is given, else 0");
  s.string("porosity.region", "where the porous medium is: all (whole domain) or band (a y-band)")
      .fallback(std::string("all"))
      .choices({"all", "band"});
  s.reals("porosity.band", "m", "y-range [y_lo, y_hi] of the porous band (region = band)")
      .length(2, 2);
}

}  // namespace lbdem::fluid
