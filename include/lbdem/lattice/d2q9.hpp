// D2Q9 velocity set, physics.md §2.1 order (rest, 4 faces, 4 diagonals).
#pragma once
#include <array>

#include "lbdem/lattice/lattice.hpp"

namespace lbdem::lattice {

struct D2Q9 {
  static constexpr int D = 2;
  static constexpr int Q = 9;
  static constexpr double cs2 = 1.0 / 3.0;
  static constexpr const char* name = "D2Q9";
  static constexpr std::array<std::array<int, 3>, Q> c{{{0, 0, 0},
                                                        {1, 0, 0},
                                                        {0, 1, 0},
                                                        {-1, 0, 0},
                                                        {0, -1, 0},
                                                        {1, 1, 0},
                                                        {-1, 1, 0},
                                                        {-1, -1, 0},
                                                        {1, -1, 0}}};
  static constexpr std::array<double, Q> w{4.0 / 9,  1.0 / 9,  1.0 / 9,  1.0 / 9, 1.0 / 9,
                                           1.0 / 36, 1.0 / 36, 1.0 / 36, 1.0 / 36};
  static constexpr std::array<int, Q> opp = make_opposites<Q>(c);
};

static_assert(D2Q9::opp[1] == 3 && D2Q9::opp[5] == 7 && D2Q9::opp[8] == 6);

}  // namespace lbdem::lattice
