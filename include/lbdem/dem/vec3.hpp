// A plain 3-vector for the DEM hot loops (no alignment requirements, trivially copyable).
#pragma once
#include <cmath>

#include "lbdem/core/real.hpp"

namespace lbdem::dem {

struct V3 {
  Real x = 0, y = 0, z = 0;
};

inline V3 operator+(V3 a, V3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline V3 operator-(V3 a, V3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline V3 operator-(V3 a) {
  return {-a.x, -a.y, -a.z};
}
inline V3 operator*(Real s, V3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
inline V3& operator+=(V3& a, V3 b) {
  a.x += b.x;
  a.y += b.y;
  a.z += b.z;
  return a;
}
inline V3& operator-=(V3& a, V3 b) {
  a.x -= b.x;
  a.y -= b.y;
  a.z -= b.z;
  return a;
}
inline Real dot(V3 a, V3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline Real norm(V3 a) {
  return std::sqrt(dot(a, a));
}

}  // namespace lbdem::dem
