// Cell averages of any function: tensor Gauss-Legendre (nodes from GSL's glfixed tables) for smooth data,
// GSL's adaptive QAG in 1D for discontinuous data. Errors of schemes above order 2 must be measured against these,
// never against point values (DESIGN.md section 10).
#pragma once

#include <functional>
#include <vector>

#include "core/grid.hpp"

namespace masslab::core {

struct GaussLegendre {
  explicit GaussLegendre(int points);  // nodes and weights on [-1, 1]
  std::vector<double> nodes, weights;
};

struct QuadratureSpec {
  int points = 8;             // Gauss-Legendre points per axis
  bool adaptive = false;      // 1D only: GSL QAG to `tolerance` (absolute and relative)
  double tolerance = 1e-13;
};

template <int D>
double cell_average(const std::function<double(const Vec<D>&)>& f, const Vec<D>& lo, const Vec<D>& hi,
                    const GaussLegendre& rule);

double adaptive_average_1d(const std::function<double(double)>& f, double a, double b, double tolerance);

// Averages of f over every interior cell of the grid, x-fastest order.
template <int D>
std::vector<double> cell_averages(const Grid<D>& grid, const std::function<double(const Vec<D>&)>& f,
                                  const QuadratureSpec& spec);

}  // namespace masslab::core
