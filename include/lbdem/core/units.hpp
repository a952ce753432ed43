// SI <-> lattice conversion (physics.md §1.1). Physical = lattice × factor.
#pragma once
#include "lbdem/core/real.hpp"

namespace lbdem {

class UnitConverter {
 public:
  UnitConverter() = default;
  UnitConverter(Real dx, Real dt, Real rho) : dx_(dx), dt_(dt), rho_(rho) {}

  Real dx() const { return dx_; }
  Real dt() const { return dt_; }
  Real rho() const { return rho_; }

  Real length() const { return dx_; }
  Real time() const { return dt_; }
  Real velocity() const { return dx_ / dt_; }
  Real kinematic_viscosity() const { return dx_ * dx_ / dt_; }
  Real pressure() const { return rho_ * dx_ * dx_ / (dt_ * dt_); }
  Real force() const { return rho_ * dx_ * dx_ * dx_ * dx_ / (dt_ * dt_); }
  Real force_density() const { return rho_ * dx_ / (dt_ * dt_); }
  Real mass() const { return rho_ * dx_ * dx_ * dx_; }

  Real velocity_to_lattice(Real u_si) const { return u_si / velocity(); }
  Real velocity_to_si(Real u_lu) const { return u_lu * velocity(); }
  Real viscosity_to_lattice(Real nu_si) const { return nu_si / kinematic_viscosity(); }
  Real force_density_to_lattice(Real f_si) const { return f_si / force_density(); }
  Real pressure_to_si(Real p_lu) const { return p_lu * pressure(); }

 private:
  Real dx_ = 1, dt_ = 1, rho_ = 1;
};

}  // namespace lbdem
