// What the coupling sees of the fluid (design.md: the coupling is above the fluid and the
// particles and reaches each through a narrow view): the grid, the macroscopic fields, the
// exchange fields it writes, and the switch that stops stepping a steady one-way field.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "lbdem/fluid/fluid_solver.hpp"

namespace lbdem::fluid {

/// The fluid grid: node (i, j, k) sits at lo + (i + ½, j + ½, k + ½)·dx (physics.md §2.5).
struct GridView {
  int dim = 3;
  std::array<int, 3> n{1, 1, 1};
  std::array<bool, 3> periodic{false, false, false};
  std::array<double, 3> lo{0, 0, 0};    ///< m
  double dx = 1, dt = 1;                ///< m, s
  double rho_f = 1000, mu = 1e-3;       ///< kg/m³, Pa s
  std::array<double, 3> G{0, 0, 0};     ///< lattice body acceleration on the fluid
  const std::uint8_t* fluid = nullptr;  ///< per box node (x fastest): 1 fluid, 0 solid
  /// The x ends are an inlet and an outlet: their nodes' post-collision populations are set
  /// by the boundary condition after every sweep (what their collision used is discarded).
  bool open_x = false;
};

class FluidPort {
 public:
  virtual ~FluidPort() = default;
  virtual GridView grid() const = 0;
  /// ρ/ρ_f and the (superficial) velocity, lattice units, at every box node (3 per node).
  virtual void fields(std::vector<double>& rho, std::vector<double>& u) const = 0;
  /// Ask for the coupled sweep (before initialize(); allocates nothing, so `check` stays free).
  virtual void request_exchange() = 0;
  /// The fields the coupled sweep reads (after initialize()); the coupling writes them between
  /// fluid steps. Null unless requested.
  virtual ExchangeFields* exchange() = 0;
  /// Stop (true) or resume stepping: a converged steady field in one-way runs costs nothing.
  virtual void set_frozen(bool frozen) = 0;
  virtual bool frozen() const = 0;
  /// The conserved lattice momentum Σ f c over fluid nodes and the fluid mass Σ ρ (lattice).
  virtual std::array<double, 3> momentum() const = 0;
  virtual double mass() const = 0;
  /// Advance the fluid alone by `steps` steps (develop the flow before particles move).
  virtual void advance(long steps) = 0;
  /// The developed (analytic) velocity of the drive at ξ = position/dx, lattice units;
  /// false when the scene has none (box, Taylor–Green).
  virtual bool analytic_velocity(const double xi[3], double u[3]) const = 0;
  /// Pa: the pressure drop the fluid measures (series.csv "pressure_drop": between its two
  /// measurement planes, scaled to the geometry length, physics.md §2.6) from ρ/ρ_f as fields()
  /// gives it (so a caller that has the fields does not pay for them twice).
  virtual double measured_pressure_drop(const std::vector<double>& rho) const = 0;
  /// Pa: the pressure drop of the developed flow of the drive over the geometry length; 0 when
  /// there is no closed form.
  virtual double analytic_pressure_drop() const = 0;
};

}  // namespace lbdem::fluid
