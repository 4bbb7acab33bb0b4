// Separable cell averages: one-dimensional Gauss-Legendre rows per term and axis, multiplied cell by cell.
#include "core/separable.hpp"

#include <cstddef>
#include <utility>

#include "core/parallel_for.hpp"

namespace masslab::core {

template <int D>
std::vector<double> separable_cell_averages(const Grid<D>& grid, const SeparableForm<D>& form,
                                            const QuadratureSpec& spec) {
  const GaussLegendre rule(spec.points);
  const std::size_t nt = form.terms.size();
  // rows[t][a][i]: (1/2) sum_j w_j f_{t,a}(mid + half xi_j) on cell i of axis a, with the cell's lo, hi, mid and
  // half computed as the tensor rule computes them.
  std::vector<std::array<std::vector<double>, D>> rows(nt);
  for (std::size_t t = 0; t < nt; ++t)
    for (int a = 0; a < D; ++a) {
      const int n = grid.cells(a);
      auto& row = rows[t][a];
      row.resize(n);
      for (int i = 0; i < n; ++i) {
        Index<D> k{};
        k[a] = i;
        const double lo = grid.cell_lo(k)[a], hi = lo + grid.dx()[a];
        const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
        double sum = 0.0;
        for (std::size_t j = 0; j < rule.nodes.size(); ++j)
          sum += rule.weights[j] * form.terms[t].factor[a](mid + half * rule.nodes[j]);
        row[i] = 0.5 * sum;
      }
    }
  const long n = static_cast<long>(grid.interior_size()), nx = grid.cells(0), slabs = n / nx;
  std::vector<double> out(n);
  // One x row per iteration; every cell's value depends on its own products only, whatever the thread.
  parallel_for(slabs, n * static_cast<long>(nt), [&](long s) {
    Index<D> k{};
    long rest = s;
    for (int a = 1; a < D; ++a) {
      k[a] = static_cast<int>(rest % grid.cells(a));
      rest /= grid.cells(a);
    }
    double* o = out.data() + s * nx;
    for (long i = 0; i < nx; ++i) o[i] = form.offset;
    for (std::size_t t = 0; t < nt; ++t) {
      double transverse = form.terms[t].coefficient;
      for (int a = 1; a < D; ++a) transverse *= rows[t][a][k[a]];
      const double* rx = rows[t][0].data();
      for (long i = 0; i < nx; ++i) o[i] += transverse * rx[i];
    }
  });
  return out;
}

template <int D>
SeparableForm<D> composed(const SeparableForm<D>& form, std::array<std::function<double(double)>, D> foot,
                          double factor) {
  SeparableForm<D> out;
  out.offset = form.offset * factor;
  for (const auto& term : form.terms) {
    SeparableTerm<D> t;
    t.coefficient = term.coefficient * factor;
    for (int a = 0; a < D; ++a) t.factor[a] = [f = term.factor[a], x = foot[a]](double s) { return f(x(s)); };
    out.terms.push_back(std::move(t));
  }
  return out;
}

template std::vector<double> separable_cell_averages<1>(const Grid<1>&, const SeparableForm<1>&,
                                                        const QuadratureSpec&);
template std::vector<double> separable_cell_averages<2>(const Grid<2>&, const SeparableForm<2>&,
                                                        const QuadratureSpec&);
template std::vector<double> separable_cell_averages<3>(const Grid<3>&, const SeparableForm<3>&,
                                                        const QuadratureSpec&);
template SeparableForm<1> composed<1>(const SeparableForm<1>&, std::array<std::function<double(double)>, 1>, double);
template SeparableForm<2> composed<2>(const SeparableForm<2>&, std::array<std::function<double(double)>, 2>, double);
template SeparableForm<3> composed<3>(const SeparableForm<3>&, std::array<std::function<double(double)>, 3>, double);

}  // namespace masslab::core
