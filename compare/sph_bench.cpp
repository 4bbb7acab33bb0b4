// sph_throughput: timings of the neighbour search and the summation density on the case's lattice.
#include "compare/sph_bench.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <limits>

#include "sph/density.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"
#include "sph/sph_solver.hpp"

namespace masslab::compare {

template <int D>
SphThroughput sph_throughput(const core::Case<D>& c, int threads, int repeats) {
  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  core::CaseSource source = c.source;
  const sph::SphSettings s = sph::read_sph_settings(c, source);
  const sph::KernelKind kernel = s.kernel_kind;
  const double h = s.h_over_dx * sph::mean_spacing(c.box, s.particles);
  const double support = sph::kernel_support(kernel) * h;
  // Masses do not change the work: two Gauss points per axis keep the set-up short.
  core::QuadratureSpec quadrature = c.quadrature;
  quadrature.points = std::min(quadrature.points, 2);
  const sph::ParticleSet<D> p = sph::lattice_particles(c.box, s.particles, c.rho0, quadrature, h,
                                                       sph::LatticeSpec{s.jitter, s.seed, {}, {}});
  const int previous = omp_get_max_threads();
  if (threads > 0) omp_set_num_threads(threads);
  SphThroughput out;
  out.kernel = sph::kernel_name(kernel);
  out.h_over_dx = s.h_over_dx;
  out.particles = static_cast<long>(p.size());
  out.threads = omp_get_max_threads();
  out.repeats = std::max(1, repeats);
  std::vector<double> rho(p.size());
  double best_build = std::numeric_limits<double>::infinity(), best_density = best_build, best_verlet = best_build;
  // One list object rebuilt each repeat, as the solver does (its buffers are reused): the first build pays the
  // page faults and is not counted.
  sph::NeighbourList<D> list(c.box, support * (1 + sph::kSkinFraction));
  list.build(p.x);
  for (int r = 0; r < out.repeats; ++r) {
    auto t0 = Clock::now();
    sph::CellList<D> cells(c.box, support);
    cells.build(p.x);
    const double build = since(t0);
    t0 = Clock::now();
    out.pairs = sph::summation_density<D>(kernel, cells, p.m, std::span<const double>(&h, 1), rho);
    const double density = since(t0);
    if (build + density < best_build + best_density) {
      best_build = build;
      best_density = density;
    }
    t0 = Clock::now();
    list.build(p.x);
    best_verlet = std::min(best_verlet, since(t0));
    out.verlet_pairs_per_particle = static_cast<double>(list.pair_count()) / std::max<std::size_t>(p.size(), 1);
  }
  omp_set_num_threads(previous);
  out.cell_build_s = best_build;
  out.density_s = best_density;
  out.pair_interactions_per_s = out.pairs / (best_build + best_density);
  out.cell_build_s_per_particle = best_build / std::max<long>(out.particles, 1);
  out.verlet_build_s_per_particle = best_verlet / std::max<long>(out.particles, 1);
  return out;
}

template SphThroughput sph_throughput<1>(const core::Case<1>&, int, int);
template SphThroughput sph_throughput<2>(const core::Case<2>&, int, int);
template SphThroughput sph_throughput<3>(const core::Case<3>&, int, int);

}  // namespace masslab::compare
