// Cell averages of any function: tensor Gauss-Legendre (nodes from GSL's glfixed tables) for smooth data,
// GSL's adaptive QAG in 1D for discontinuous data, and an error-controlled rule for data of unknown smoothness
// (user expressions) that finds the cells a jump cuts. Errors of schemes above order 2 must be measured against
// these, never against point values (DESIGN.md section 10).
#pragma once

#include <functional>
#include <span>
#include <utility>
#include <vector>

#include "core/compact_support.hpp"
#include "core/grid.hpp"

namespace masslab::core {

struct GaussLegendre {
  explicit GaussLegendre(int points);  // nodes and weights on [-1, 1]
  std::vector<double> nodes, weights;
};

struct QuadratureSpec {
  int points = 8;                 // Gauss-Legendre points per axis
  bool adaptive = false;          // 1D only: GSL QAG to `tolerance` (absolute and relative) on every cell
  // Per cell, the points-rule is checked against a rule of two fewer points and its interpolant against the
  // values at the cell's corners, edge and face centres; a cell that fails (a jump inside it) gets QAG in 1D
  // and is bisected in 2D (down to 1/64 of a cell) and 3D (down to 1/8).
  bool error_controlled = false;
  double tolerance = 1e-13;
  // Points per axis for exact averages traced along characteristics in 2D and 3D (every node is an ODE
  // solve): 3 gives 1e-9 relative on a cosine bell of radius 10 cells, far below any scheme's error there.
  // exact.quadrature sets it with `points`.
  int traced_points = 3;
};

// A function evaluated at many points at once (a block of cells' quadrature nodes): out[k] = f(x[k]). Exact
// solutions traced along characteristics integrate a whole block as one system.
template <int D>
using PointBatch = std::function<void(std::span<const Vec<D>> x, std::span<double> out)>;

template <int D>
double cell_average(const std::function<double(const Vec<D>&)>& f, const Vec<D>& lo, const Vec<D>& hi,
                    const GaussLegendre& rule);

// GSL's QAG to `tolerance`. Its round-off and iteration-limit statuses are expected on jumps and are returned,
// not reported: a program using it turns GSL's error handler off once at start (gsl_set_error_handler_off(), as
// masslab's main and the tests' main do), since switching that process-wide handler per call races under OpenMP.
double adaptive_average_1d(const std::function<double(double)>& f, double a, double b, double tolerance);

// The averages of f over the intervals [a_k, b_k] by the rule `spec` names (Gauss-Legendre, adaptive or
// error-controlled), the rules built once for all of them.
std::vector<double> interval_averages(const std::function<double(double)>& f,
                                      std::span<const std::pair<double, double>> intervals,
                                      const QuadratureSpec& spec);

// Averages of f over every interior cell of the grid, x-fastest order. Blocks of cells are evaluated in
// parallel; the result does not depend on the thread count. A profile that carries its separable form
// (core/separable.hpp) is averaged, in 2D and 3D under the fixed tensor rule, by one-dimensional rows: the same
// rule to round-off, n D evaluations per cell instead of n^D. A profile that knows where it is constant
// (core/compact_support.hpp), or a `region` passed here, gives the cells of that region the rule's average of
// the constant, computed once (the same bits as evaluating their nodes), in blocks of cells that lie in it whole.
template <int D>
std::vector<double> cell_averages(const Grid<D>& grid, const PointBatch<D>& f, const QuadratureSpec& spec,
                                  const ConstantRegion<D>& region = {});
template <int D>
std::vector<double> cell_averages(const Grid<D>& grid, const std::function<double(const Vec<D>&)>& f,
                                  const QuadratureSpec& spec);

}  // namespace masslab::core
