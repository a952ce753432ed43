// Walls of the particle domain (physics.md §4.6): flat walls on every wall axis of the geometry
// and the pipe's cylindrical wall (concave, R* = r R_c/(R_c - r)). Pure geometry here; the
// force law is the particle-wall ContactMaterial in the solver.
#pragma once
#include <cmath>
#include <vector>

#include "lbdem/dem/vec3.hpp"

namespace lbdem::dem {

struct Wall {
  enum class Kind { kPlane, kCylinder } kind = Kind::kPlane;
  int axis = 0;         ///< plane: normal axis
  Real position = 0;    ///< plane: coordinate of the plane along `axis`
  Real inward = 1;      ///< plane: +1 if the domain lies at larger coordinates
  Real yc = 0, zc = 0;  ///< cylinder: axis (along x) position
  Real radius = 0;      ///< cylinder radius R_c
};

/// Overlap, unit normal n (from the particle towards the wall) and effective radius.
struct WallContactGeom {
  Real delta;
  V3 n;
  Real R_eff;
};

inline WallContactGeom wall_geometry(const Wall& w, V3 x, Real r) {
  if (w.kind == Wall::Kind::kPlane) {
    const Real c = w.axis == 0 ? x.x : w.axis == 1 ? x.y : x.z;
    const Real dist = (c - w.position) * w.inward;
    V3 n{};
    (w.axis == 0 ? n.x : w.axis == 1 ? n.y : n.z) = -w.inward;
    return {r - dist, n, r};
  }
  // Inside a cylinder: δ = ϱ + r - R_c, n = +ϱ̂ (radially outward), R* = r R_c/(R_c - r).
  const Real dy = x.y - w.yc, dz = x.z - w.zc;
  const Real rho = std::sqrt(dy * dy + dz * dz);
  V3 n{0, rho > 0 ? dy / rho : 1.0, rho > 0 ? dz / rho : 0.0};
  return {rho + r - w.radius, n, r * w.radius / (w.radius - r)};
}

}  // namespace lbdem::dem
