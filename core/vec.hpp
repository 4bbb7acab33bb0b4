// Geometric vector and cell index types shared by every solver.
// Vec<D> is Eigen's fixed-size column vector: the one geometric vector type of masslab (DESIGN.md section 3).
#pragma once

#include <Eigen/Core>
#include <array>
#include <span>

namespace masslab::core {

template <int D>
using Vec = Eigen::Matrix<double, D, 1>;

template <int D>
using Index = std::array<int, D>;

// Component a of x, or 0 past the dimension: lets (x, y, z) expressions take a point of any D.
template <int D>
double component(const Vec<D>& x, int a) {
  return a < D ? x[a] : 0.0;
}

// The first D numbers of v (a case's list of D coordinates) as a point.
template <int D>
Vec<D> to_vec(std::span<const double> v) {
  return Eigen::Map<const Vec<D>>(v.data());
}

}  // namespace masslab::core
