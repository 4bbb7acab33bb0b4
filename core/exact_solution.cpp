// ExactSolution: closed-form characteristics, batched backward tracing, and 1D face preimages.
#include "core/exact_solution.hpp"

#include <algorithm>
#include <cmath>
#include <span>

#include "core/first_exception.hpp"

namespace masslab::core {

template <int D>
ExactSolution<D>::ExactSolution(Box<D> box, Profile<D> rho0, VelocityField<D> u, Path path)
    : box_(std::move(box)), rho0_(std::move(rho0)), u_(std::move(u)),
      use_closed_form_(path == Path::kClosedFormIfKnown && static_cast<bool>(u_.characteristic)) {}

template <int D>
std::pair<Vec<D>, double> ExactSolution<D>::characteristic(const Vec<D>& x, double t) const {
  if (t == 0.0) return {x, 1.0};
  if (use_closed_form_)
    if (auto closed = u_.characteristic(x, t)) return *closed;
  Vec<D> foot;
  double factor = 1.0;
  CharacteristicTracer<D>(u_, box_).trace(std::span<const Vec<D>>(&x, 1), t, std::span<Vec<D>>(&foot, 1),
                                          std::span<double>(&factor, 1));
  return {foot, factor};
}

template <int D>
double ExactSolution<D>::operator()(const Vec<D>& x, double t) const {
  const auto [foot, factor] = characteristic(x, t);
  return rho0_.value(box_.wrap(foot)) * factor;
}

template <int D>
std::vector<double> ExactSolution<D>::initial_averages(const Grid<D>& grid, const QuadratureSpec& spec) const {
  // Kept up to 2^21 cells (16 MiB): a larger grid is computed again rather than held twice.
  constexpr std::size_t kMaxKept = std::size_t{1} << 21;
  InitialCache& c = *cache_;
  std::lock_guard lock(c.mutex);
  const bool same = !c.averages.empty() && c.lo == grid.lo() && c.hi == grid.hi() && c.cells == grid.cells() &&
                    c.first == grid.first() && c.points == spec.points && c.adaptive == spec.adaptive &&
                    c.error_controlled == spec.error_controlled && c.tolerance == spec.tolerance;
  if (same) return c.averages;
  std::vector<double> averages = core::cell_averages<D>(grid, rho0_.value, spec);
  if (averages.size() <= kMaxKept) {
    c.lo = grid.lo();
    c.hi = grid.hi();
    c.cells = grid.cells();
    c.first = grid.first();
    c.points = spec.points;
    c.adaptive = spec.adaptive;
    c.error_controlled = spec.error_controlled;
    c.tolerance = spec.tolerance;
    c.averages = averages;
  }
  return averages;
}

template <int D>
bool ExactSolution<D>::returns_home(double t) const {
  if (D == 1 || !use_closed_form_) return false;
  Index<D> k{};
  for (;;) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = box_.lo[a] + (0.25 + 0.25 * k[a]) * box_.length(a);
    const auto closed = u_.characteristic(x, t);
    if (!closed || !(std::abs(closed->second - 1.0) <= 1e-15)) return false;
    const Vec<D> foot = box_.wrap(closed->first);
    for (int a = 0; a < D; ++a)
      if (!(std::abs(foot[a] - x[a]) <= 1e-15 * box_.length(a))) return false;
    int a = 0;
    while (a < D && ++k[a] == 3) k[a++] = 0;
    if (a == D) return true;
  }
}

template <int D>
std::optional<SeparableForm<D>> ExactSolution<D>::separable_at(double t) const {
  const SeparableForm<D>* form = separable_form<D>(rho0_.value);
  // The catalogue fields whose closed form maps each axis on its own: X_a = x_a - U_a t and
  // X_a = x0_a + (x_a - x0_a) e^{-a_a t}; periodic wrapping acts axis by axis too.
  if (!form || !use_closed_form_ || (u_.name != "uniform" && u_.name != "linear")) return std::nullopt;
  const Vec<D> centre = 0.5 * (box_.lo + box_.hi);
  const auto at_centre = u_.characteristic(centre, t);
  if (!at_centre) return std::nullopt;
  std::array<std::function<double(double)>, D> foot;
  for (int a = 0; a < D; ++a)
    foot[a] = [this, a, t, centre](double s) {
      Vec<D> x = centre;
      x[a] = s;
      return box_.wrap(u_.characteristic(x, t)->first)[a];
    };
  return composed<D>(*form, std::move(foot), at_centre->second);
}

template <int D>
std::optional<std::vector<double>> ExactSolution<D>::separable_averages(const Grid<D>& grid, double t,
                                                                        int points) const {
  QuadratureSpec spec;
  spec.points = points;
  if (!separable_rule_applies<D>(spec)) return std::nullopt;
  const auto form = separable_at(t);
  if (!form) return std::nullopt;
  return separable_cell_averages<D>(grid, *form, spec);
}

template <int D>
bool ExactSolution<D>::traced_at(double t) const {
  if (D == 1 || t == 0.0 || !u_.u) return false;
  const Vec<D> centre = 0.5 * (box_.lo + box_.hi);
  return !(use_closed_form_ && u_.characteristic(centre, t));  // cell_averages' test for its closed form
}

template <int D>
std::vector<double> ExactSolution<D>::cell_averages(const Grid<D>& grid, double t, const QuadratureSpec& spec) const {
  if (t == 0.0) return initial_averages(grid, spec);
  // A closed form, unless it does not apply at this time (a reversing field between periods).
  const Vec<D> centre = 0.5 * (box_.lo + box_.hi);
  if (!u_.u || (use_closed_form_ && u_.characteristic(centre, t))) {
    if (returns_home(t)) return initial_averages(grid, spec);
    if (separable_rule_applies<D>(spec))
      if (const auto form = separable_at(t)) return separable_cell_averages<D>(grid, *form, spec);
    // A uniform translation (X = x - U t, factor 1) moves where a compact profile is constant with it.
    ConstantRegion<D> region;
    if (use_closed_form_ && u_.u && u_.name == "uniform")
      region = translated_region<D>(rho0_.value, box_, u_.u(centre, t) * t);
    return core::cell_averages<D>(
        grid,
        PointBatch<D>([&](std::span<const Vec<D>> x, std::span<double> out) {
          for (std::size_t k = 0; k < x.size(); ++k) out[k] = (*this)(x[k], t);
        }),
        spec, region);
  }
  if (D == 1 && box_.all_periodic()) return face_preimage_averages(grid, t, spec);
  const CharacteristicTracer<D> tracer(u_, box_);
  QuadratureSpec traced = spec;
  if (D > 1) {
    // The traced rule, as it is: an expression profile's error control (this rule against one of two fewer
    // points, to 1e-10) cannot pass with 3 points on any non-constant data, and bisected every cell to 1/64,
    // 4096 sub-cells of traced nodes each (a 32^2 compare ran for over 10 minutes). Tracing itself is held to
    // about 1e-10 (TraceTolerance), and exact.quadrature sets the points.
    traced.points = spec.traced_points;
    traced.error_controlled = false;
  }
  return core::cell_averages<D>(
      grid,
      PointBatch<D>([&](std::span<const Vec<D>> x, std::span<double> out) {
        std::vector<Vec<D>> feet(x.size());
        tracer.trace(x, t, feet, out);
        for (std::size_t k = 0; k < x.size(); ++k) out[k] *= rho0_.value(box_.wrap(feet[k]));
      }),
      traced);
}

template <int D>
std::vector<double> ExactSolution<D>::face_preimage_averages(const Grid<D>& grid, double t,
                                                             const QuadratureSpec& spec) const {
  const long n = grid.cells(0);
  const double lo = box_.lo[0], length = box_.length(0), dx = grid.dx()[0];
  // The feet of the n + 1 faces, in blocks traced in parallel (a fixed block size: thread-count independent).
  std::vector<Vec<D>> faces(n + 1), feet(n + 1);
  for (long f = 0; f < n; ++f) faces[f] = Vec<D>::Constant(grid.cell_lo(Index<D>{static_cast<int>(f)})[0]);
  faces[n] = Vec<D>::Constant(faces[n - 1][0] + dx);
  // A face off by delta moves delta * rho0 / dx of mass: the faces are traced 100 times tighter than points.
  TraceTolerance tight;
  tight.position = 1e-14;
  const CharacteristicTracer<D> tracer(u_, box_, tight);
  constexpr long kBlock = 64;
  const long blocks = (n + 1 + kBlock - 1) / kBlock;
  FirstException error;
#pragma omp parallel for schedule(dynamic) if (blocks > 1)
  for (long b = 0; b < blocks; ++b) {
    const long first = b * kBlock, count = std::min(kBlock, n + 1 - first);
    error.capture([&] {
      tracer.trace(std::span<const Vec<D>>(faces).subspan(first, count), t,
                   std::span<Vec<D>>(feet).subspan(first, count), {});
    });
  }
  error.rethrow();
  // Mass of rho0 on [a, b] (b - a <= one period): split where the line wraps, each piece shifted by whole periods.
  auto rho0 = [&](double s) { return rho0_.value(Vec<D>::Constant(s)); };
  std::vector<std::pair<double, double>> pieces;
  std::vector<long> cell_of;
  for (long i = 0; i < n; ++i) {
    double a = feet[i][0];
    const double b = feet[i + 1][0];
    while (a < b) {
      const double periods = std::floor((a - lo) / length);
      const double shift = periods * length, end = std::min(b, lo + shift + length);
      if (!(end > a)) break;
      pieces.push_back({a - shift, end - shift});
      cell_of.push_back(i);
      a = end;
    }
  }
  const auto averages = interval_averages(rho0, pieces, spec);
  std::vector<double> mass(n, 0.0);
  for (std::size_t k = 0; k < pieces.size(); ++k)
    mass[cell_of[k]] += (pieces[k].second - pieces[k].first) * averages[k];
  std::vector<double> out(n);
  for (long i = 0; i < n; ++i) out[i] = mass[i] / dx;
  return out;
}

template <int D>
void ExactSolution<D>::check_traceable(double t_end) const {
  if (use_closed_form_ || !u_.u || !(t_end > 0)) return;
  constexpr int kPerAxis = D == 1 ? 17 : (D == 2 ? 7 : 4);
  std::vector<Vec<D>> probes;
  Index<D> k{};
  for (;;) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = box_.lo[a] + (k[a] + 0.5) / kPerAxis * box_.length(a);
    probes.push_back(x);
    int a = 0;
    while (a < D && ++k[a] == kPerAxis) k[a++] = 0;
    if (a == D) break;
  }
  TraceTolerance budget;
  budget.max_steps = 20000;
  const CharacteristicTracer<D> tracer(u_, box_, budget);
  std::vector<Vec<D>> feet(1);
  std::vector<double> factors(1);
  for (const auto& x : probes) tracer.trace(std::span<const Vec<D>>(&x, 1), t_end, feet, factors);
}

template class ExactSolution<1>;
template class ExactSolution<2>;
template class ExactSolution<3>;

}  // namespace masslab::core
