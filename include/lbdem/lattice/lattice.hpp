// The lattice concept: a velocity set with constexpr velocities, weights and opposites
// (physics.md §2.1). Lattices are compile-time template parameters of every fluid kernel.
#pragma once
#include <array>
#include <concepts>

namespace lbdem::lattice {

/// A lattice L provides D, Q, c[Q][3] (z = 0 in 2D), w[Q], opp[Q], cs2 and a name.
template <class L>
concept Lattice = requires {
  { L::D } -> std::convertible_to<int>;
  { L::Q } -> std::convertible_to<int>;
  L::c[0][0];
  L::w[0];
  L::opp[0];
  { L::cs2 } -> std::convertible_to<double>;
  { L::name } -> std::convertible_to<const char*>;
};

/// opp[i]: the index of -c_i, generated from the velocity table.
template <int Q>
constexpr std::array<int, Q> make_opposites(const std::array<std::array<int, 3>, Q>& c) {
  std::array<int, Q> o{};
  for (int i = 0; i < Q; ++i)
    for (int j = 0; j < Q; ++j)
      if (c[j][0] == -c[i][0] && c[j][1] == -c[i][1] && c[j][2] == -c[i][2]) o[i] = j;
  return o;
}

}  // namespace lbdem::lattice
