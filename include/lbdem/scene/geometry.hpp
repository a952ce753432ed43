// The simulation domain shared by fluid and particles: shape, extent, periodicity, grid.
// Node convention (physics.md §2.5): fluid nodes sit at cell centres x_j = (j + 1/2) dx.
#pragma once
#include <array>
#include <string>

#include "lbdem/core/real.hpp"

namespace lbdem::scene {

class Deck;
class Schema;

enum class Shape { kChannel, kDuct, kPipe, kBox };

struct Geometry {
  int dimension = 2;  ///< 2 or 3
  Shape shape = Shape::kChannel;
  std::array<Real, 3> lo{0, 0, 0};  ///< m, domain box (pipe: bounding box of the section)
  std::array<Real, 3> hi{0, 0, 0};  ///< m
  std::array<bool, 3> periodic{false, false, false};
  Real radius = 0;                    ///< m, pipe only; axis along x through the section centre
  std::array<Real, 2> axis_yz{0, 0};  ///< m, pipe axis position (y, z)
  int cells_across = 0;               ///< nodes across the height (pipe: across the diameter)
  Real dx = 0;                        ///< m, lattice spacing
  std::array<int, 3> cells{1, 1, 1};  ///< lattice nodes per axis (z = 1 in 2D)

  Real length() const { return hi[0] - lo[0]; }
  Real height() const { return hi[1] - lo[1]; }
  Real extent(int axis) const { return hi[axis] - lo[axis]; }
  /// Is axis bounded by a wall (not periodic)? x is a wall only for a box.
  bool wall_on(int axis) const;
  /// Inside the fluid/particle region (pipe: inside the cylinder).
  bool inside(Real x, Real y, Real z) const;
};

void declare_geometry_keys(Schema& s);
Geometry geometry_from_deck(const Deck& d);
std::string to_string(Shape s);

}  // namespace lbdem::scene
