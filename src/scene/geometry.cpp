#include "lbdem/scene/geometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "lbdem/scene/deck.hpp"

namespace lbdem::scene {

std::string to_string(Shape s) {
  switch (s) {
    case Shape::kChannel:
      return "channel";
    case Shape::kDuct:
      return "duct";
    case Shape::kPipe:
      return "pipe";
    case Shape::kBox:
      return "box";
  }
  return "?";
}

void declare_geometry_keys(Schema& s) {
  s.table("geometry", "The domain: its shape, size, periodic axes and lattice resolution.", false);
  s.string("geometry.shape",
           "channel: walls at y = 0 and y = height (3D: periodic in z, depth = width); "
           "duct: 3D rectangular duct, walls at y and z faces; pipe: 3D circular pipe along x; "
           "box: walls on every axis that is not periodic")
      .fallback(std::string("channel"))
      .choices({"channel", "duct", "pipe", "box"});
  s.real("geometry.length", "m", "extent along x, the flow direction").required().above(0);
  s.real("geometry.height", "m", "extent along y (channel, duct, box); not used by pipe")
      .above(0)
      .derived_default("pipe: 2·radius");
  s.real("geometry.width", "m", "extent along z (3D only); pipe: not used")
      .above(0)
      .derived_default("= height");
  s.real("geometry.radius", "m", "pipe radius (pipe only)").above(0);
  s.strings("geometry.periodic", "axes that wrap around, e.g. [\"x\"]")
      .fallback(std::vector<std::string>{})
      .choices({"x", "y", "z"})
      .length(0, 3);
  s.integer("geometry.cells_across", "-",
            "lattice nodes across the height (pipe: across the diameter); sets dx")
      .fallback(20LL)
      .range(2, 100000);
}

bool Geometry::wall_on(int axis) const {
  if (periodic[axis]) return false;
  if (axis >= dimension) return false;
  if (shape == Shape::kPipe) return false;  // the curved wall, not axis faces
  if (axis == 0) return shape == Shape::kBox;
  if (shape == Shape::kChannel && axis == 2) return false;
  return true;
}

bool Geometry::inside(Real x, Real y, Real z) const {
  if (x < lo[0] || x > hi[0] || y < lo[1] || y > hi[1]) return false;
  if (dimension == 3 && (z < lo[2] || z > hi[2])) return false;
  if (shape == Shape::kPipe) {
    const Real dy = y - axis_yz[0], dz = z - axis_yz[1];
    return dy * dy + dz * dz <= radius * radius;
  }
  return true;
}

Geometry geometry_from_deck(const Deck& d) {
  Geometry g;
  g.dimension = static_cast<int>(d.integer("simulation.dimension"));
  const std::string& shape = d.string("geometry.shape");
  g.shape = shape == "channel" ? Shape::kChannel
            : shape == "duct"  ? Shape::kDuct
            : shape == "pipe"  ? Shape::kPipe
                               : Shape::kBox;
  if (g.dimension == 2 && (g.shape == Shape::kDuct || g.shape == Shape::kPipe))
    d.fail("geometry.shape", fmt::format("\"{}\" needs simulation.dimension = 3", shape));
  const Real L = d.real("geometry.length");
  Real H = 0, W = 0;
  if (g.shape == Shape::kPipe) {
    if (!d.has_value("geometry.radius")) d.fail("geometry.radius", "a pipe needs geometry.radius");
    if (d.given("geometry.height") || d.given("geometry.width"))
      d.fail(d.given("geometry.height") ? "geometry.height" : "geometry.width",
             "a pipe is sized by geometry.radius; remove height/width");
    g.radius = d.real("geometry.radius");
    H = W = 2 * g.radius;
    g.axis_yz = {g.radius, g.radius};
  } else {
    if (d.has_value("geometry.radius"))
      d.fail("geometry.radius", "radius is for shape = \"pipe\" only");
    if (!d.has_value("geometry.height")) d.fail("geometry.height", "missing: set the height");
    H = d.real("geometry.height");
    W = d.has_value("geometry.width") ? d.real("geometry.width") : H;
    if (g.dimension == 2 && d.given("geometry.width"))
      d.fail("geometry.width", "width is the z extent; a 2D deck has none");
  }
  g.lo = {0, 0, 0};
  g.hi = {L, H, g.dimension == 3 ? W : 0};
  for (const auto& a : d.strings("geometry.periodic")) {
    const int axis = a[0] - 'x';
    if (axis >= g.dimension)
      d.fail("geometry.periodic", fmt::format("axis {} does not exist in 2D", a));
    if (g.shape == Shape::kPipe && axis > 0)
      d.fail("geometry.periodic", "a pipe can only be periodic along x");
    g.periodic[axis] = true;
  }
  if (g.shape == Shape::kChannel && g.dimension == 3) g.periodic[2] = true;
  g.cells_across = static_cast<int>(d.integer("geometry.cells_across"));
  g.dx = H / g.cells_across;
  for (int a = 0; a < g.dimension; ++a) {
    const Real n = g.extent(a) / g.dx;
    if (!(n < 1e9))  // also inf: lround would overflow and the check below pass on nx = 1
      d.fail(a == 0 ? "geometry.length" : "geometry.width",
             fmt::format("extent {:g} m is {:g} cells of dx = {:g} m: more than a grid can hold; "
                         "shorten it or lower geometry.cells_across",
                         g.extent(a), n, g.dx));
    g.cells[a] = std::max(1, static_cast<int>(std::lround(n)));
    if (std::abs(n - g.cells[a]) > 1e-6 * n)
      d.fail(a == 0 ? "geometry.length" : "geometry.width",
             fmt::format("extent {:g} m is not a whole number of cells of dx = {:g} m ({:.4f} "
                         "cells); adjust it or geometry.cells_across",
                         g.extent(a), g.dx, n));
  }
  return g;
}

}  // namespace lbdem::scene
