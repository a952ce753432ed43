// Scalar and small-vector types used everywhere.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <numbers>

namespace lbdem {

using Real = double;  // SI quantities, DEM state, macroscopic fields
using Index = std::int64_t;
using Vec2 = Eigen::Matrix<Real, 2, 1>;
using Vec3 = Eigen::Matrix<Real, 3, 1>;

inline constexpr Real kPi = std::numbers::pi_v<Real>;

}  // namespace lbdem
