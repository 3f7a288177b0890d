#pragma once
// Dimension is a compile-time parameter: everything that stores a position or a velocity uses
// Vec, so going to 3D changes kDim and the few places that are explicitly 2D (rigid rotation,
// lattice generation), which say so where they are.
#include <Eigen/Core>

namespace surge::sim {

inline constexpr int kDim = 2;
using Vec = Eigen::Matrix<double, kDim, 1>;

}  // namespace surge::sim
