// D3Q19 velocity set (physics.md §2.1): rest, the 6 faces, the 12 edges; each velocity is
// followed by its opposite so opp[] is cheap (generated and checked below).
#pragma once
#include <array>

#include "lbdem/lattice/lattice.hpp"

namespace lbdem::lattice {

struct D3Q19 {
  static constexpr int D = 3;
  static constexpr int Q = 19;
  static constexpr double cs2 = 1.0 / 3.0;
  static constexpr const char* name = "D3Q19";
  static constexpr std::array<std::array<int, 3>, Q> c{{{0, 0, 0},
                                                        {1, 0, 0},
                                                        {-1, 0, 0},
                                                        {0, 1, 0},
                                                        {0, -1, 0},
                                                        {0, 0, 1},
                                                        {0, 0, -1},
                                                        {1, 1, 0},
                                                        {-1, -1, 0},
                                                        {1, -1, 0},
                                                        {-1, 1, 0},
                                                        {1, 0, 1},
                                                        {-1, 0, -1},
                                                        {1, 0, -1},
                                                        {-1, 0, 1},
                                                        {0, 1, 1},
                                                        {0, -1, -1},
                                                        {0, 1, -1},
                                                        {0, -1, 1}}};
  static constexpr std::array<double, Q> w{1.0 / 3,  1.0 / 18, 1.0 / 18, 1.0 / 18, 1.0 / 18,
                                           1.0 / 18, 1.0 / 18, 1.0 / 36, 1.0 / 36, 1.0 / 36,
                                           1.0 / 36, 1.0 / 36, 1.0 / 36, 1.0 / 36, 1.0 / 36,
                                           1.0 / 36, 1.0 / 36, 1.0 / 36, 1.0 / 36};
  static constexpr std::array<int, Q> opp = make_opposites<Q>(c);
};

static_assert(D3Q19::opp[1] == 2 && D3Q19::opp[7] == 8 && D3Q19::opp[17] == 18);

}  // namespace lbdem::lattice
