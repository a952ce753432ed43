// Compile-time loops over lattice directions and c_i·u products without multiplications by
// 0 or ±1 (strict IEEE forbids the compiler to drop them itself).
#pragma once
#include <type_traits>
#include <utility>

namespace lbdem::fluid {

/// Calls f(std::integral_constant<int, I>{}) for I = 0 … N-1, fully unrolled.
template <int N, class F>
inline __attribute__((always_inline)) void static_for(F&& f) {
  [&]<int... I>(std::integer_sequence<int, I...>) __attribute__((always_inline)) {
    (f(std::integral_constant<int, I>{}), ...);
  }
  (std::make_integer_sequence<int, N>{});
}

template <int A, class V>
inline __attribute__((always_inline)) V signed_term(V v) {
  if constexpr (A > 0)
    return v;
  else
    return -v;
}

/// c·v for an integer vector c with components in {-1, 0, 1}.
template <int A, int B, int C, class V>
inline __attribute__((always_inline)) V cdot(V x, V y, V z) {
  if constexpr (A != 0 && B != 0 && C != 0)
    return signed_term<A>(x) + signed_term<B>(y) + signed_term<C>(z);
  else if constexpr (A != 0 && B != 0)
    return signed_term<A>(x) + signed_term<B>(y);
  else if constexpr (A != 0 && C != 0)
    return signed_term<A>(x) + signed_term<C>(z);
  else if constexpr (B != 0 && C != 0)
    return signed_term<B>(y) + signed_term<C>(z);
  else if constexpr (A != 0)
    return signed_term<A>(x);
  else if constexpr (B != 0)
    return signed_term<B>(y);
  else if constexpr (C != 0)
    return signed_term<C>(z);
  else
    return V{};
}

/// c_i·v for direction I of lattice L.
template <class L, int I, class V>
inline __attribute__((always_inline)) V cdot_i(V x, V y, V z) {
  return cdot<L::c[I][0], L::c[I][1], L::c[I][2]>(x, y, z);
}

}  // namespace lbdem::fluid
