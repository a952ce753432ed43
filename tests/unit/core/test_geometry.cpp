// Geometry from decks: grid spacing, node counts, conflicts.
#include <gtest/gtest.h>

#include "lbdem/core/error.hpp"
#include "lbdem/scene/geometry.hpp"
#include "lbdem/scene/simulation.hpp"

using namespace lbdem::scene;

namespace {
Geometry geom(const std::string& toml) {
  return geometry_from_deck(Deck::from_string(toml, full_schema()));
}
}  // namespace

TEST(Geometry, Channel2D) {
  const Geometry g = geom(
      "[simulation]\ndimension = 2\n[geometry]\nlength = 1e-3\nheight = 0.25e-3\n"
      "cells_across = 50\nperiodic = [\"x\"]\n");
  EXPECT_DOUBLE_EQ(g.dx, 5e-6);
  EXPECT_EQ(g.cells[0], 200);
  EXPECT_EQ(g.cells[1], 50);
  EXPECT_EQ(g.cells[2], 1);
  EXPECT_TRUE(g.periodic[0]);
  EXPECT_TRUE(g.wall_on(1));
  EXPECT_FALSE(g.wall_on(0));
}

TEST(Geometry, PipeSizedByRadius) {
  const Geometry g = geom(
      "[simulation]\ndimension = 3\n[geometry]\nshape = \"pipe\"\nlength = 2e-3\n"
      "radius = 0.125e-3\ncells_across = 25\n");
  EXPECT_DOUBLE_EQ(g.dx, 10e-6);
  EXPECT_EQ(g.cells[0], 200);
  EXPECT_EQ(g.cells[1], 25);
  EXPECT_EQ(g.cells[2], 25);
  EXPECT_TRUE(g.inside(1e-3, 0.125e-3, 0.125e-3));
  EXPECT_FALSE(g.inside(1e-3, 0.0, 0.0));
}

TEST(Geometry, Conflicts) {
  EXPECT_THROW(geom("[simulation]\ndimension = 2\n[geometry]\nshape = \"pipe\"\nlength = 1e-3\n"
                    "radius = 1e-4\n"),
               lbdem::DeckError);
  EXPECT_THROW(geom("[simulation]\ndimension = 3\n[geometry]\nshape = \"pipe\"\nlength = 1e-3\n"
                    "radius = 1e-4\nheight = 1e-4\n"),
               lbdem::DeckError);
  // length must be a whole number of cells
  EXPECT_THROW(geom("[simulation]\ndimension = 2\n[geometry]\nlength = 1.035e-3\nheight = 1e-4\n"
                    "cells_across = 10\n"),
               lbdem::DeckError);
}
