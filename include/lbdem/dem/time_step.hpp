// Automatic DEM time step (physics.md §4.7): safety × min(0.2 T_Rayleigh, t_Hertz/30 at the
// largest expected impact speed, T_JKR/30 (oscillation about the zero-load equilibrium),
// T_SJKR/30 (the same in the SJKR well), τ_drag/5 when a drag is present).
#pragma once
#include <string>
#include <vector>

#include "lbdem/core/real.hpp"

namespace lbdem::dem {

struct TimeStepInputs {
  Real r_min = 0;         ///< m, smallest radius
  Real density = 0;       ///< kg/m³
  Real youngs = 0;        ///< Pa, E of the particles
  Real poisson = 0;       ///< -
  Real E_pair = 0;        ///< Pa, E* particle-particle
  Real E_wall = 0;        ///< Pa, E* particle-wall (0: no walls)
  Real gamma_pair = 0;    ///< J/m² (0: Hertz)
  Real gamma_wall = 0;    ///< J/m² (0: Hertz or no wall adhesion)
  Real k_pair = 0;        ///< J/m³, SJKR cohesion energy density particle-particle (0: none)
  Real k_wall = 0;        ///< J/m³, SJKR particle-wall (0: none)
  Real impact_speed = 0;  ///< m/s
  Real drag_time = 0;     ///< s, 0: no drag
};

struct TimeStepCriterion {
  std::string name;   ///< "Rayleigh", "Hertz collision", "JKR oscillation", "SJKR oscillation",
                      ///< "drag relaxation"
  Real time = 0;      ///< s, the physical time scale
  Real fraction = 0;  ///< the fraction of it that is allowed
  Real bound() const { return time * fraction; }
};

/// Every criterion that applies, in a fixed order.
std::vector<TimeStepCriterion> time_step_criteria(const TimeStepInputs& in);
/// safety × the smallest bound; `which` receives the name of the criterion that set it.
Real automatic_time_step(const std::vector<TimeStepCriterion>& c, Real safety, std::string* which);

}  // namespace lbdem::dem
