// Validation measurements for two-body decks ([particles.validation] case): follow particles
// 0 and 1 (or particle 0 and its nearest wall) every step and compare with the closed forms.
#pragma once
#include <memory>
#include <string>

#include "lbdem/dem/dem_solver.hpp"
#include "lbdem/scene/module.hpp"

namespace lbdem::dem {

class ValidationProbe {
 public:
  virtual ~ValidationProbe() = default;
  virtual void update(const DemSolver& s) = 0;
  virtual void results(const DemSolver& s, scene::NamedValues& out) const = 0;
};

std::shared_ptr<ValidationProbe> make_probe(const std::string& vcase, DemSolver& s,
                                            Real restitution);

}  // namespace lbdem::dem
