// Access to the solver behind a fluid module (tests, tools); nullptr for other modules or
// before initialize().
#pragma once
#include "lbdem/fluid/fluid_solver.hpp"
#include "lbdem/scene/module.hpp"

namespace lbdem::fluid {

const Solver* solver_of(const scene::Module& m);

}  // namespace lbdem::fluid
