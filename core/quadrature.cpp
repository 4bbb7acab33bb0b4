// Gauss-Legendre tensor rules and GSL adaptive quadrature for cell averages.
#include "core/quadrature.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/first_exception.hpp"
#include "core/separable.hpp"

namespace masslab::core {

GaussLegendre::GaussLegendre(int points) : nodes(points), weights(points) {
  if (points < 1) throw std::invalid_argument("GaussLegendre: need at least one point");
  std::unique_ptr<gsl_integration_glfixed_table, decltype(&gsl_integration_glfixed_table_free)> table(
      gsl_integration_glfixed_table_alloc(points), &gsl_integration_glfixed_table_free);
  for (int k = 0; k < points; ++k) gsl_integration_glfixed_point(-1.0, 1.0, k, &nodes[k], &weights[k], table.get());
}

template <int D>
double cell_average(const std::function<double(const Vec<D>&)>& f, const Vec<D>& lo, const Vec<D>& hi,
                    const GaussLegendre& rule) {
  const int n = static_cast<int>(rule.nodes.size());
  const Vec<D> mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  Index<D> k{};
  double sum = 0.0;
  for (;;) {
    Vec<D> x;
    double w = 1.0;
    for (int a = 0; a < D; ++a) {
      x[a] = mid[a] + half[a] * rule.nodes[k[a]];
      w *= rule.weights[k[a]];
    }
    sum += w * f(x);
    int a = 0;
    while (a < D && ++k[a] == n) k[a++] = 0;
    if (a == D) break;
  }
  return sum / (1 << D);  // weights on [-1, 1]^D sum to 2^D
}

double adaptive_average_1d(const std::function<double(double)>& f, double a, double b, double tolerance) {
  constexpr std::size_t kLimit = 2000;
  std::unique_ptr<gsl_integration_workspace, decltype(&gsl_integration_workspace_free)> ws(
      gsl_integration_workspace_alloc(kLimit), &gsl_integration_workspace_free);
  gsl_function g;
  g.function = [](double x, void* p) { return (*static_cast<const std::function<double(double)>*>(p))(x); };
  g.params = const_cast<std::function<double(double)>*>(&f);
  double result = 0, error = 0;
  // GSL's error handler is a process-wide switch: the program turns it off once at start (quadrature.hpp).
  const int status = gsl_integration_qag(&g, a, b, tolerance, tolerance, kLimit, GSL_INTEG_GAUSS21, ws.get(),
                                         &result, &error);
  // Round-off limits (GSL_EROUND) on a jump are expected at this tolerance; anything else is a failure.
  if (status != GSL_SUCCESS && status != GSL_EROUND && status != GSL_EMAXITER)
    throw std::runtime_error(std::string("adaptive quadrature failed: ") + gsl_strerror(status));
  return result / (b - a);
}

namespace {

// A tensor rule on [-1, 1]^D with its nodes in cell_average's order (x fastest) and the weight products.
template <int D>
struct TensorRule {
  std::vector<Vec<D>> xi;
  std::vector<double> w;
  explicit TensorRule(const GaussLegendre& rule) {
    const int n = static_cast<int>(rule.nodes.size());
    Index<D> k{};
    for (;;) {
      Vec<D> x;
      double weight = 1.0;
      for (int a = 0; a < D; ++a) {
        x[a] = rule.nodes[k[a]];
        weight *= rule.weights[k[a]];
      }
      xi.push_back(x);
      w.push_back(weight);
      int a = 0;
      while (a < D && ++k[a] == n) k[a++] = 0;
      if (a == D) break;
    }
  }
};

// The 3^D points {-1, 0, 1}^D of a cell (corners, edge and face centres, centre) and the Lagrange weights of a
// rule's nodes at them: the rule's interpolant there, compared with f, shows a jump between the outermost nodes
// and the cell's faces that no interior rule sees.
template <int D>
struct CheckPoints {
  std::vector<Vec<D>> xi;
  std::vector<std::vector<double>> weights;  // [check point][node]
  explicit CheckPoints(const GaussLegendre& rule) {
    const int n = static_cast<int>(rule.nodes.size());
    auto lagrange = [&](int k, double s) {
      double l = 1.0;
      for (int j = 0; j < n; ++j)
        if (j != k) l *= (s - rule.nodes[j]) / (rule.nodes[k] - rule.nodes[j]);
      return l;
    };
    const TensorRule<D> nodes(rule);
    Index<D> c{};
    for (;;) {
      Vec<D> s;
      for (int a = 0; a < D; ++a) s[a] = c[a] - 1.0;
      xi.push_back(s);
      std::vector<double> row(nodes.xi.size());
      Index<D> k{};
      for (std::size_t m = 0; m < row.size(); ++m) {
        double l = 1.0;
        for (int a = 0; a < D; ++a) l *= lagrange(k[a], s[a]);
        row[m] = l;
        int a = 0;
        while (a < D && ++k[a] == n) k[a++] = 0;
      }
      weights.push_back(std::move(row));
      int a = 0;
      while (a < D && ++c[a] == 3) c[a++] = 0;
      if (a == D) break;
    }
  }
};

// Relative agreement (to the largest |f| of the block) that passes a cell: of the two rules' averages, and of the
// interpolant with f at the check points (looser: extrapolation to a corner amplifies the rule's error).
constexpr double kAverageAgreement = 1e-10;
constexpr double kPointAgreement = 1e-8;

// The rules of a spec, built once per call.
template <int D>
struct CellRules {
  TensorRule<D> main;
  TensorRule<D> low;
  CheckPoints<D> check;
  int max_depth;
  CellRules(const QuadratureSpec& spec, int max_depth_)
      : main(GaussLegendre(spec.points)), low(GaussLegendre(std::max(1, spec.points - 2))),
        check(GaussLegendre(spec.points)), max_depth(max_depth_) {}
};

template <int D>
struct Cell {
  Vec<D> lo, hi;
};

// Averages over `cells` with one batch evaluation of all their nodes; with `controlled`, a cell that fails the
// checks is bisected (depth < rules.max_depth) or, in 1D, flagged in `needs_adaptive` for QAG.
template <int D>
void block_averages(std::span<const Cell<D>> cells, const PointBatch<D>& f, const CellRules<D>& rules,
                    bool controlled, int depth, std::span<double> out, std::vector<char>* needs_adaptive) {
  const std::size_t nm = rules.main.xi.size(), nl = controlled ? rules.low.xi.size() : 0,
                    nc = controlled ? rules.check.xi.size() : 0, per_cell = nm + nl + nc;
  std::vector<Vec<D>> x(cells.size() * per_cell);
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const Vec<D> mid = 0.5 * (cells[c].lo + cells[c].hi), half = 0.5 * (cells[c].hi - cells[c].lo);
    Vec<D>* p = x.data() + c * per_cell;
    auto place = [&](const Vec<D>& xi) {
      Vec<D> y;
      for (int a = 0; a < D; ++a) y[a] = mid[a] + half[a] * xi[a];
      *p++ = y;
    };
    for (const auto& xi : rules.main.xi) place(xi);
    for (std::size_t k = 0; k < nl; ++k) place(rules.low.xi[k]);
    for (std::size_t k = 0; k < nc; ++k) place(rules.check.xi[k]);
  }
  std::vector<double> v(x.size());
  f(x, v);
  double scale = 0.0;
  for (double value : v) scale = std::max(scale, std::abs(value));
  std::vector<Cell<D>> refine;
  std::vector<std::size_t> refine_of;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const double* fc = v.data() + c * per_cell;
    double sum = 0.0;
    for (std::size_t k = 0; k < nm; ++k) sum += rules.main.w[k] * fc[k];
    out[c] = sum / (1 << D);  // weights on [-1, 1]^D sum to 2^D
    if (!controlled) continue;
    double low = 0.0;
    for (std::size_t k = 0; k < nl; ++k) low += rules.low.w[k] * fc[nm + k];
    bool ok = std::abs(out[c] - low / (1 << D)) <= kAverageAgreement * scale;
    for (std::size_t q = 0; ok && q < nc; ++q) {
      double interpolant = 0.0;
      for (std::size_t k = 0; k < nm; ++k) interpolant += rules.check.weights[q][k] * fc[k];
      ok = std::abs(interpolant - fc[nm + nl + q]) <= kPointAgreement * scale;
    }
    if (ok) continue;
    if (D == 1) {
      (*needs_adaptive)[c] = 1;
    } else if (depth < rules.max_depth) {
      refine_of.push_back(c);
      const Vec<D> mid = 0.5 * (cells[c].lo + cells[c].hi);
      for (int child = 0; child < (1 << D); ++child) {
        Cell<D> s = cells[c];
        for (int a = 0; a < D; ++a) (child >> a & 1 ? s.lo : s.hi)[a] = mid[a];
        refine.push_back(s);
      }
    }
  }
  if (refine.empty()) return;
  std::vector<double> children(refine.size());
  block_averages<D>(refine, f, rules, true, depth + 1, children, nullptr);
  for (std::size_t r = 0; r < refine_of.size(); ++r) {
    double sum = 0.0;
    for (int child = 0; child < (1 << D); ++child) sum += children[r * (1 << D) + child];
    out[refine_of[r]] = sum / (1 << D);
  }
}

// Cells per block: one batch (one system of characteristics for an exact solution), and the unit of parallel
// work. Fixed, so that the averages do not depend on the thread count.
constexpr long kBlockCells = 4;

}  // namespace

std::vector<double> interval_averages(const std::function<double(double)>& f,
                                      std::span<const std::pair<double, double>> intervals,
                                      const QuadratureSpec& spec) {
  std::vector<double> out(intervals.size());
  if (spec.adaptive) {
    for (std::size_t k = 0; k < intervals.size(); ++k)
      out[k] = adaptive_average_1d(f, intervals[k].first, intervals[k].second, spec.tolerance);
    return out;
  }
  const CellRules<1> rules(spec, 0);
  std::vector<Cell<1>> cells(intervals.size());
  for (std::size_t k = 0; k < intervals.size(); ++k)
    cells[k] = {Vec<1>(intervals[k].first), Vec<1>(intervals[k].second)};
  std::vector<char> needs_adaptive(intervals.size(), 0);
  block_averages<1>(
      cells,
      [&](std::span<const Vec<1>> x, std::span<double> values) {
        for (std::size_t k = 0; k < x.size(); ++k) values[k] = f(x[k][0]);
      },
      rules, spec.error_controlled, 0, out, &needs_adaptive);
  for (std::size_t k = 0; k < intervals.size(); ++k)
    if (needs_adaptive[k]) out[k] = adaptive_average_1d(f, intervals[k].first, intervals[k].second, spec.tolerance);
  return out;
}

template <int D>
std::vector<double> cell_averages(const Grid<D>& grid, const PointBatch<D>& f, const QuadratureSpec& spec,
                                  const ConstantRegion<D>& region) {
  const long n = static_cast<long>(grid.interior_size());
  std::vector<double> out(n);
  auto cell_at = [&](long k) {
    Index<D> i;
    for (int a = 0; a < D; ++a) {
      i[a] = static_cast<int>(k % grid.cells(a));
      k /= grid.cells(a);
    }
    const Vec<D> lo = grid.cell_lo(i);
    return Cell<D>{lo, lo + grid.dx()};
  };
  auto pointwise = [&](const Vec<D>& x) {
    double value = 0.0;
    f(std::span<const Vec<D>>(&x, 1), std::span<double>(&value, 1));
    return value;
  };
  // The 1D adaptive rule: a few hundred cells of QAG, serial.
  if (D == 1 && spec.adaptive) {
    for (long k = 0; k < n; ++k) {
      const Cell<D> c = cell_at(k);
      out[k] = adaptive_average_1d([&](double s) { return pointwise(Vec<D>::Constant(s)); }, c.lo[0], c.hi[0],
                                   spec.tolerance);
    }
    return out;
  }
  const CellRules<D> rules(spec, D == 2 ? 6 : 3);
  std::vector<char> needs_adaptive(D == 1 ? n : 0, 0);
  const long blocks = (n + kBlockCells - 1) / kBlockCells;
  const long nodes = n * static_cast<long>(rules.main.xi.size());
  // The average of a cell where f is region.value at every node: block_averages' sum, in its order. With the
  // error-controlled rule such a cell passes every check (the rules and the interpolant agree on a constant to
  // round-off), so that is its average there too; whole blocks only, since a block's checks share one scale.
  double constant_average = 0.0;
  for (double w : rules.main.w) constant_average += w * region.value;
  constant_average /= (1 << D);
  // Whole x-rows in the region first (one test a row), then the cells of the other rows one by one.
  const long nx = grid.cells(0), rows = n / nx;
  std::vector<char> row_constant(region.constant_on ? rows : 0, 0);
  for (long r = 0; r < static_cast<long>(row_constant.size()); ++r) {
    const Cell<D> first_cell = cell_at(r * nx), last_cell = cell_at(r * nx + nx - 1);
    row_constant[r] = region.constant_on(first_cell.lo, last_cell.hi);
  }
  FirstException error;
  // Over blocks in parallel (f must be safe to call from several OpenMP threads: profiles, exact solutions and
  // expressions are).
#pragma omp parallel for schedule(dynamic, 16) if (nodes >= 32768)
  for (long b = 0; b < blocks; ++b) {
    const long first = b * kBlockCells, count = std::min(kBlockCells, n - first);
    bool constant = static_cast<bool>(region.constant_on);
    for (long k = 0; constant && k < count; ++k) {
      if (row_constant[(first + k) / nx]) continue;
      const Cell<D> cell = cell_at(first + k);
      constant = region.constant_on(cell.lo, cell.hi);
    }
    if (constant) {
      std::fill_n(out.begin() + first, count, constant_average);
      continue;
    }
    Cell<D> cells_on_stack[kBlockCells];
    for (long k = 0; k < count; ++k) cells_on_stack[k] = cell_at(first + k);
    const std::span<const Cell<D>> cells(cells_on_stack, static_cast<std::size_t>(count));
    error.capture([&] {
      std::vector<char> flags(count, 0);
      block_averages<D>(cells, f, rules, spec.error_controlled, 0, std::span<double>(out).subspan(first, count),
                        &flags);
      if constexpr (D == 1)
        for (long k = 0; k < count; ++k) needs_adaptive[first + k] = flags[k];
    });
  }
  error.rethrow();
  if constexpr (D == 1)
    for (long k = 0; k < n; ++k)
      if (needs_adaptive[k]) {
        const Cell<D> c = cell_at(k);
        out[k] = adaptive_average_1d([&](double s) { return pointwise(Vec<D>::Constant(s)); }, c.lo[0], c.hi[0],
                                     spec.tolerance);
      }
  return out;
}

template <int D>
std::vector<double> cell_averages(const Grid<D>& grid, const std::function<double(const Vec<D>&)>& f,
                                  const QuadratureSpec& spec) {
  if (separable_rule_applies<D>(spec))
    if (const SeparableForm<D>* form = separable_form<D>(f)) return separable_cell_averages<D>(grid, *form, spec);
  return cell_averages<D>(
      grid,
      PointBatch<D>([&f](std::span<const Vec<D>> x, std::span<double> out) {
        for (std::size_t k = 0; k < x.size(); ++k) out[k] = f(x[k]);
      }),
      spec, constant_region<D>(f));
}

template double cell_average<1>(const std::function<double(const Vec<1>&)>&, const Vec<1>&, const Vec<1>&,
                                const GaussLegendre&);
template double cell_average<2>(const std::function<double(const Vec<2>&)>&, const Vec<2>&, const Vec<2>&,
                                const GaussLegendre&);
template double cell_average<3>(const std::function<double(const Vec<3>&)>&, const Vec<3>&, const Vec<3>&,
                                const GaussLegendre&);
template std::vector<double> cell_averages<1>(const Grid<1>&, const std::function<double(const Vec<1>&)>&,
                                              const QuadratureSpec&);
template std::vector<double> cell_averages<1>(const Grid<1>&, const PointBatch<1>&, const QuadratureSpec&,
                                              const ConstantRegion<1>&);
template std::vector<double> cell_averages<2>(const Grid<2>&, const PointBatch<2>&, const QuadratureSpec&,
                                              const ConstantRegion<2>&);
template std::vector<double> cell_averages<3>(const Grid<3>&, const PointBatch<3>&, const QuadratureSpec&,
                                              const ConstantRegion<3>&);
template std::vector<double> cell_averages<2>(const Grid<2>&, const std::function<double(const Vec<2>&)>&,
                                              const QuadratureSpec&);
template std::vector<double> cell_averages<3>(const Grid<3>&, const std::function<double(const Vec<3>&)>&,
                                              const QuadratureSpec&);

}  // namespace masslab::core
