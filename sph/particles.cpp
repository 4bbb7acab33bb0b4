// Lattice particles with exact cell masses m_i = integral over cell_i of rho0 (Gauss-Legendre tensor rule, or GSL
// QAG in 1D for discontinuous profiles; expression profiles by the error-controlled rule of core::cell_averages,
// separable profiles in 2D and 3D by its one-dimensional rows), seeded jitter (std::mt19937_64), reservoir layers
// on open axes.
#include "sph/particles.hpp"
#include "sph/parallel.hpp"

#include "core/grid.hpp"
#include "core/separable.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

namespace masslab::sph {

template <int D>
Vec<D> lattice_spacing(const core::Box<D>& box, const std::vector<int>& counts) {
  if (counts.size() != static_cast<std::size_t>(D)) throw std::invalid_argument("lattice: one count per axis needed");
  Vec<D> dx;
  for (int a = 0; a < D; ++a) dx[a] = box.length(a) / counts[a];
  return dx;
}

template <int D>
double mean_spacing(const core::Box<D>& box, const std::vector<int>& counts) {
  return std::pow(lattice_spacing(box, counts).prod(), 1.0 / D);
}

template <int D>
ParticleSet<D> lattice_particles(const core::Box<D>& box, const std::vector<int>& counts, const core::Profile<D>& rho0,
                                 const core::QuadratureSpec& quadrature, double h0, const LatticeSpec& spec) {
  const Vec<D> dx = lattice_spacing(box, counts);
  std::array<int, D> first{}, extent{};
  long total = 1;
  for (int a = 0; a < D; ++a) {
    const bool open = !box.periodic(a);
    const int below = open && !spec.reservoir_lo.empty() ? spec.reservoir_lo[a] : 0;
    const int above = open && !spec.reservoir_hi.empty() ? spec.reservoir_hi[a] : 0;
    first[a] = -below;
    extent[a] = counts[a] + below + above;
    total *= extent[a];
  }
  ParticleSet<D> p;
  p.x.resize(total);
  p.m.resize(total);
  p.x0.resize(total);
  p.rho0_x0.resize(total);
  p.h.assign(total, h0);
  const core::GaussLegendre rule(quadrature.points);
  const double volume = dx.prod();
  // Error-controlled rules (expression profiles: a cell cut by a jump gets QAG in 1D, bisection in 2D and 3D) and
  // separable profiles are averaged over the lattice as one grid, x fastest like the particles.
  std::vector<double> grid_averages;
  if (quadrature.error_controlled ||
      (core::separable_rule_applies<D>(quadrature) && core::separable_form<D>(rho0.value))) {
    Vec<D> lo = box.lo, hi = box.hi;
    core::Index<D> cells;
    for (int a = 0; a < D; ++a) {
      cells[a] = extent[a];
      if (extent[a] == counts[a]) continue;
      lo[a] = box.lo[a] + first[a] * dx[a];
      hi[a] = lo[a] + extent[a] * dx[a];
    }
    grid_averages = core::cell_averages<D>(core::Grid<D>(lo, hi, cells), rho0.value, quadrature);
  }
  // Profiles may be evaluated from several threads (every mass is its own cell's); QAG's failure throws, which
  // must not leave an OpenMP loop, so the 1D adaptive rule stays serial.
  const bool parallel = !quadrature.adaptive;
  auto cell_of = [&](long n) {
    Vec<D> lo;
    for (int a = 0; a < D; ++a) {
      lo[a] = box.lo[a] + (first[a] + n % extent[a]) * dx[a];
      n /= extent[a];
    }
    return lo;
  };
#pragma omp parallel for schedule(static) if (parallel && worth_threads(total))
  for (long n = 0; n < total; ++n) {
    const Vec<D> lo = cell_of(n), hi = lo + dx;
    double average;
    if (!grid_averages.empty()) {
      average = grid_averages[n];
    } else if constexpr (D == 1) {
      if (quadrature.adaptive) {
        average = core::adaptive_average_1d([&](double s) { return rho0.value(Vec<1>(s)); }, lo[0], hi[0],
                                            quadrature.tolerance);
      } else {
        average = core::cell_average<D>(rho0.value, lo, hi, rule);
      }
    } else {
      average = core::cell_average<D>(rho0.value, lo, hi, rule);
    }
    p.m[n] = average * volume;
    p.x[n] = lo + 0.5 * dx;
  }
  if (spec.jitter > 0) {
    std::mt19937_64 engine(static_cast<std::uint64_t>(spec.seed));
    std::uniform_real_distribution<double> shift(-spec.jitter, spec.jitter);
    for (long n = 0; n < total; ++n)
      for (int a = 0; a < D; ++a) p.x[n][a] += shift(engine) * dx[a];
  }
  for (long n = 0; n < total; ++n) {
    p.x0[n] = p.x[n];
    p.rho0_x0[n] = rho0.value(p.x[n]);
  }
  p.rho = p.rho0_x0;
  return p;
}

#define MASSLAB_INSTANTIATE(D)                                                                                     \
  template Vec<D> lattice_spacing<D>(const core::Box<D>&, const std::vector<int>&);                                \
  template double mean_spacing<D>(const core::Box<D>&, const std::vector<int>&);                                   \
  template ParticleSet<D> lattice_particles<D>(const core::Box<D>&, const std::vector<int>&, const core::Profile<D>&, \
                                               const core::QuadratureSpec&, double, const LatticeSpec&);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

}  // namespace masslab::sph
