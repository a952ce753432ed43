// Every [coupling] key (docs/deck.md is generated from these doc strings).
#include <string>

#include "lbdem/coupling/coupling_module.hpp"
#include "lbdem/scene/deck.hpp"

namespace lbdem::coupling {

void declare_keys(scene::Schema& s) {
  s.table("coupling",
          "Unresolved fluid–particle coupling on the fluid's grid (physics.md §5). Required when a "
          "deck has both [fluid] and [particles].");
  s.string("coupling.mode",
           "one_way: particles feel the fluid, the fluid does not feel them; two_way: the "
           "particles' volume (fluid fraction ε) and reaction force act on the fluid (3D only)")
      .fallback(std::string("one_way"))
      .choices({"one_way", "two_way"});
  s.string("coupling.fluid_field",
           "one-way only: steady (bring the LBM flow to steady state, then stop stepping it); "
           "analytic (the developed channel/pipe profile stands in for the LBM field, the "
           "paper's assumption); lbm (step the fluid every loop step)")
      .fallback(std::string("steady"))
      .choices({"steady", "analytic", "lbm"});
  s.real("coupling.steady_tolerance", "-",
         "steady: stop developing when max‖Δu‖ over 100 fluid steps is below this times max‖u‖")
      .fallback(1e-7)
      .above(0);
  s.integer("coupling.steady_max_steps", "-", "steady: at most this many fluid steps to develop")
      .fallback(200000LL)
      .at_least(0);
  s.string("coupling.kernel",
           "interpolation/spreading kernel (one pair of adjoint operators): hat (2 nodes per "
           "axis) or peskin4 (4 nodes per axis)")
      .fallback(std::string("peskin4"))
      .choices({"hat", "peskin4"});
  s.integer("coupling.filter_passes", "-",
            "passes of the conservative 1-2-1 diffusion filter per axis after deposition (and "
            "before interpolation, as its adjoint); each adds Δx²/2 to the kernel variance")
      .fallback(0LL)
      .range(0, 64);
  s.real("coupling.filter_width", "m",
         "target kernel width σ instead of filter_passes: passes = ceil(2(σ²/Δx² − v_kernel))")
      .above(0);
  s.string("coupling.drag", "drag closure (physics.md §5.4, model-A convention)")
      .fallback(std::string("stokes"))
      .choices({"stokes", "schiller_naumann", "di_felice", "beetstra", "tenneti"});
  s.string("coupling.drag_update",
           "when a particle's drag coefficient K_p is evaluated from its slip (closures that "
           "depend on Re_p): sub_step (at every DEM sub-step, again whenever K_p would change "
           "by more than 1e-6 relative) or fluid_step (once per fluid step, at the slip of the "
           "particle's first sub-step, then held for the fluid step as CFDEM holds its drag "
           "over a coupling interval; the drag kick stays implicit in v). fluid_step lets "
           "multi-rate windows open with such closures (docs/coupling.md, \"Drag update\")")
      .fallback(std::string("sub_step"))
      .choices({"sub_step", "fluid_step"});
  s.string("coupling.interval",
           "fluid steps per loop step: the node fields, the drag and (two-way) the exchange are "
           "refreshed once per interval, as CFDEM couples every N DEM steps. auto (the largest "
           "with U_max·interval·Δt ≤ 0.02 Δx over a frozen fluid, 0.05 Δx over a live one and, "
           "two-way, interval·Δt ≤ τp/2, printed by check) or a positive integer. Over a live "
           "fluid (lbm, two_way) it needs "
           "drag_update = fluid_step (else 1); the fluid "
           "then receives the particles' impulse of the interval spread over its steps, and the "
           "semi-implicit term's momentum is returned to the particles: exact over a run")
      .fallback(std::string("auto"))
      .or_integer();
  s.boolean("coupling.stress_forces",
            "pressure-gradient and viscous-stress forces V_p ∇·σ on the particles (model A); "
            "zero with fluid_field = analytic (developed flow: ∇·σ + ρ_f G = 0)")
      .fallback(true);
  s.boolean("coupling.buoyancy", "buoyancy −ρ_f V_p g on the particles (g = particles.gravity)")
      .fallback(false);
  s.boolean("coupling.hold_suspension",
            "two-way: a uniform force density on the fluid that balances the particles' net "
            "weight (periodic boxes: the mean pressure gradient that holds a settling "
            "suspension, so total momentum stays zero)")
      .fallback(false);
  s.string("coupling.exchange",
           "two-way momentum exchange: semi_implicit (drag implicit in the fluid velocity, "
           "stable at any drag coefficient; momentum to O(Δt²)); explicit (exact Newton's "
           "third law; refused when the coupling number β·Δt/(ρ_f ε) exceeds 1)")
      .fallback(std::string("semi_implicit"))
      .choices({"semi_implicit", "explicit"});
  s.real("coupling.eps_min", "-", "smallest fluid fraction; lower values are clamped and counted")
      .fallback(0.3)
      .range(0.05, 0.95);
  s.string("coupling.self_correction",
           "undisturbed-velocity correction of the drag (physics.md §5.9): auto (on in 3D "
           "two-way, off otherwise); on; off")
      .fallback(std::string("auto"))
      .choices({"auto", "on", "off"});
  s.string("coupling.initial_velocity",
           "velocity of the free particles at the start: deck (as [particles.init] gives it) or "
           "fluid (the interpolated local fluid velocity: no start-up jolt)")
      .fallback(std::string("deck"))
      .choices({"deck", "fluid"});
  s.string("coupling.reference",
           "analytic answer reported in run.json results (*_error, for tools/convergence.py): "
           "none; settling (mean particle velocity along g against Stokes' law, with Hasimoto's "
           "periodic-image factor in a periodic cube); fixed_bed (body-force drive against the "
           "closure's pressure drop at the measured superficial velocity; Ergun and "
           "Carman–Kozeny reported)")
      .fallback(std::string("none"))
      .choices({"none", "settling", "fixed_bed"});
  s.real("coupling.self_mobility_factor", "-",
         "C in the self-mobility M = C/(μσ) of the production kernel: u' = M F at the particle "
         "(Gaussian continuum value 1/(6π^{3/2}) = 0.0299; calibration in docs/validation.md)")
      .fallback(0.02994)
      .above(0);
}

}  // namespace lbdem::coupling
