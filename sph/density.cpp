// Density pair loops, one instantiation per kernel shape (chosen once by with_kernel), OpenMP over particles in
// cell order. Each particle's sum runs over its neighbours in a fixed order, so results do not depend on threads.
#include "sph/density.hpp"
#include "sph/parallel.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace masslab::sph {
namespace {

// Per-particle arrays gathered into the sorted (cell) order of a cell list or neighbour list.
template <class T>
std::vector<T> gather(std::span<const T> values, std::span<const int> order) {
  std::vector<T> out(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) out[k] = values[order[k]];
  return out;
}

std::vector<double> gather_h(std::span<const double> h, std::span<const int> order) {
  return h.size() == 1 ? std::vector<double>(order.size(), h[0]) : gather(h, order);
}

// For every sorted particle k: sigma h_k^-D sum_j w_j f(r_kj / h_k) over the neighbours inside the support of h_k,
// self term w_k f(0) included, handed to out(k, sum). visit(k, g) calls g(k2, r^2) for the candidates of k.
template <class S, int D, class Visit, class Out>
long kernel_sums(const std::vector<double>& hs, const std::vector<double>& weights, Visit&& visit, Out&& out) {
  const int n = static_cast<int>(hs.size());
  const double f0 = S::template f<D>(0.0);
  long pairs = 0;
#pragma omp parallel for schedule(static) reduction(+ : pairs) if (worth_threads(n))
  for (int k = 0; k < n; ++k) {
    const ScaledKernel<S, D> kernel(hs[k]);
    const double s2 = kernel.support_squared();
    double acc = weights[k] * f0;
    long inside = 0;
    visit(k, [&](int k2, double r2) {
      if (r2 < s2) {
        acc += weights[k2] * kernel.f(std::sqrt(r2));
        ++inside;
      }
    });
    out(k, kernel.w_norm() * acc);
    pairs += inside;
  }
  return pairs;
}

// The candidates of a cell list (periodic images by shifts) and of Verlet lists (minimum image).
template <int D>
auto cell_candidates(const CellList<D>& cells) {
  return [&cells](int k, auto&& g) {
    cells.for_each_candidate(k, [&](int k2, const Vec<D>& d) { g(k2, squared_norm<D>(d)); });
  };
}
template <int D>
auto list_candidates(const NeighbourList<D>& list, const std::vector<Vec<D>>& xs) {
  return [&list, &xs](int k, auto&& g) {
    for (int k2 : list.neighbours(k)) g(k2, squared_norm<D>(list.box().minimum_image(xs[k] - xs[k2])));
  };
}

// One range of gathered candidates: acc += sum m_j f(r / h), inside += #(r^2 < s2), r from d = x_k - q_j.
// Unit-stride loads from the per-axis arrays, so the loop vectorises without gathers.
template <class S, int D>
[[gnu::noinline]] void sweep_candidates(const double* __restrict q0, const double* __restrict q1,
                                        const double* __restrict q2, const double* __restrict mass, std::ptrdiff_t b,
                                        std::ptrdiff_t e, double p0, double p1, double p2, double inv_h,
                                        double support2, double& acc, long& inside) {
  double acc_run = 0;
  long inside_run = 0;
#pragma omp simd reduction(+ : acc_run, inside_run)
  for (std::ptrdiff_t j = b; j < e; ++j) {
    const double d0 = p0 - q0[j];
    double r2 = d0 * d0;
    if constexpr (D > 1) {
      const double d1 = p1 - q1[j];
      r2 += d1 * d1;
    }
    if constexpr (D > 2) {
      const double d2 = p2 - q2[j];
      r2 += d2 * d2;
    }
    acc_run += mass[j] * S::template f<D>(std::sqrt(r2) * inv_h);
    inside_run += r2 < support2 ? 1 : 0;
  }
  acc += acc_run;
  inside += inside_run;
}

// The candidates of one row of cells along x, gathered once for all of its particles: the particles of the
// neighbouring rows copied into contiguous per-axis arrays grouped by x-cell, with their image shift applied
// (q = x_j - shift, so d = x_k - q). The candidates of cell cx of the row are then one contiguous range, groups
// cx - R to cx + R, which each of its particles sweeps in one long vectorised loop. One copy per candidate and
// row, shared by the row's cells (a copy per cell cost more than the sweeps). Buffers are kept between rows.
template <int D>
struct RowCandidates {
  std::array<std::vector<double>, D> q;
  std::vector<double> m;
  std::vector<std::size_t> group;  // group[cx + R]: where x-cell cx's candidates start; one past the last at the end
  std::size_t size = 0;

  void gather(const CellList<D>& cells, int row, const std::array<const double*, D>& axis, const double* mass) {
    const int reach = cells.reach_cells(), nx = cells.cells_along_x(), groups = nx + 2 * reach;
    const double lx = cells.box().length(0);
    const bool periodic_x = cells.periodic_x();
    row_begins_.clear();
    row_shift_.clear();
    cells.for_each_neighbour_row(row, [&](int first, const Vec<D>& shift) {
      row_begins_.push_back(cells.cell_begins() + first);  // x-cell cx of that row starts at [cx]
      row_shift_.push_back(shift);
    });
    // Room for all of them at once: every neighbouring row's particles, and on a periodic x its R cells at
    // each end once more (their images past the other end).
    std::size_t needed = 0;
    for (const int* b : row_begins_)
      needed += static_cast<std::size_t>(b[nx] - b[0]) +
                (periodic_x ? static_cast<std::size_t>((b[reach] - b[0]) + (b[nx] - b[nx - reach])) : 0);
    if (m.size() < needed) {
      for (auto& v : q) v.resize(needed + needed / 2);
      m.resize(needed + needed / 2);
    }
    group.resize(static_cast<std::size_t>(groups) + 1);
    size = 0;
    constexpr int a1 = D > 1 ? 1 : 0, a2 = D > 2 ? 2 : 0;
    double* __restrict q0 = q[0].data();
    double* __restrict q1 = q[a1].data();
    double* __restrict q2 = q[a2].data();
    double* __restrict mo = m.data();
    for (int g = 0; g < groups; ++g) {
      group[static_cast<std::size_t>(g)] = size;
      // Group g is x-cell g - R of every neighbouring row; past the ends of a periodic x its image (shift +L
      // below, -L above), past an open end nothing.
      const bool below = g < reach, above = g >= nx + reach;
      if ((below || above) && !periodic_x) continue;
      const int cx = below ? nx - reach + g : above ? g - nx - reach : g - reach;
      const double sx = below ? lx : above ? -lx : 0.0;
      for (std::size_t r = 0; r < row_begins_.size(); ++r) {
        // One loop for the D coordinates and the mass: a cell holds a few particles, too few for four loops.
        const int begin = row_begins_[r][cx], count = row_begins_[r][cx + 1] - begin;
        const Vec<D>& shift = row_shift_[r];
        for (int j = 0; j < count; ++j) {
          q0[size + j] = axis[0][begin + j] - sx;
          if constexpr (D > 1) q1[size + j] = axis[a1][begin + j] - shift[a1];
          if constexpr (D > 2) q2[size + j] = axis[a2][begin + j] - shift[a2];
          mo[size + j] = mass[begin + j];
        }
        size += static_cast<std::size_t>(count);
      }
    }
    group[static_cast<std::size_t>(groups)] = size;
  }

 private:
  std::vector<const int*> row_begins_;  // the neighbouring rows' cell starts and image shifts
  std::vector<Vec<D>> row_shift_;
};

// Fused cell-list summation. Where every axis has >= 3 cells (the usual case) the candidates of a row of cells
// are gathered once (RowCandidates) and each particle sweeps its cell's range of them in one branch-free
// vectorised loop (the kernel is exactly 0 beyond its support, and the self term is the candidate at r = 0). A
// particle's sum depends on its row's candidates alone, in a fixed order: the same bits for any thread count.
template <class S, int D>
long summation_cells(const CellList<D>& cells, std::span<const double> m, std::span<const double> h,
                     std::span<double> rho) {
  const auto order = cells.order();
  const int n = static_cast<int>(order.size());
  const std::vector<double> ms = gather(m, order);
  const std::vector<double> hs = gather_h(h, order);
  long pairs = 0;
  if (cells.segments_exact()) {
    std::array<const double*, D> axis;
    for (int a = 0; a < D; ++a) axis[a] = cells.sorted_axis(a).data();
    const double* mass = ms.data();
    const int rows = cells.row_count(), nx = cells.cells_along_x(), reach = cells.reach_cells();
#pragma omp parallel reduction(+ : pairs) if (worth_threads(n))
    {
      RowCandidates<D> candidates;
#pragma omp for schedule(static)
      for (int row = 0; row < rows; ++row) {
        if (cells.cell_begin(row * nx) == cells.cell_begin((row + 1) * nx)) continue;  // an empty row
        candidates.gather(cells, row, axis, mass);
        constexpr int a1 = D > 1 ? 1 : 0, a2 = D > 2 ? 2 : 0;
        for (int cx = 0; cx < nx; ++cx) {
          const std::ptrdiff_t from = static_cast<std::ptrdiff_t>(candidates.group[static_cast<std::size_t>(cx)]);
          const std::ptrdiff_t to =
              static_cast<std::ptrdiff_t>(candidates.group[static_cast<std::size_t>(cx + 2 * reach + 1)]);
          for (int k = cells.cell_begin(row * nx + cx); k < cells.cell_begin(row * nx + cx + 1); ++k) {
            const ScaledKernel<S, D> kernel(hs[k]);
            double acc = 0;
            long inside = 0;
            sweep_candidates<S, D>(candidates.q[0].data(), candidates.q[a1].data(), candidates.q[a2].data(),
                                   candidates.m.data(), from, to, axis[0][k], axis[a1][k], axis[a2][k], 1.0 / hs[k],
                                   kernel.support_squared(), acc, inside);
            rho[order[k]] = kernel.w_norm() * acc;
            pairs += inside - 1;  // the particle itself
          }
        }
      }
    }
    return pairs;
  }
  return kernel_sums<S, D>(hs, ms, cell_candidates(cells), [&](int k, double v) { rho[order[k]] = v; });
}

template <class S, int D>
long summation_list(const NeighbourList<D>& list, std::span<const Vec<D>> x, std::span<const double> m,
                    std::span<const double> h, std::span<double> rho) {
  const auto order = list.order();
  const auto xs = gather(x, order);
  return kernel_sums<S, D>(gather_h(h, order), gather(m, order), list_candidates(list, xs),
                           [&](int k, double v) { rho[order[k]] = v; });
}

template <class S, int D>
VariableHResult variable_h_impl(const NeighbourList<D>& list, std::span<double> reach,
                                std::span<const Vec<D>> x, std::span<const double> m, double eta,
                                double tolerance, int max_iterations, std::span<double> h,
                                std::span<double> rho) {
  using K = Kernel<S, D>;
  const auto order = list.order();
  const int n = static_cast<int>(order.size());
  const auto xs = gather(x, order);
  const auto ms = gather(m, order);
  const auto& box = list.box();
  VariableHResult result;
  long pairs = 0, beyond = 0;
  int iterations = 0;
  bool converged = true;
  double widest = 0;
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : pairs, beyond) reduction(max : iterations, widest) \
    reduction(&& : converged) if (worth_threads(n))
  for (int k = 0; k < n; ++k) {
    const int i = order[k];
    const double h_max = reach[i] / S::kSupport;
    bool needs_reach = false;
    const auto nb = list.neighbours(k);
    // Distances once; h changes, the positions do not.
    std::vector<double> r(nb.size());
    for (std::size_t e = 0; e < nb.size(); ++e) r[e] = std::sqrt(squared_norm<D>(box.minimum_image(xs[k] - xs[nb[e]])));
    auto evaluate = [&](double hk, double& rho_s, double& drho_dh) {
      rho_s = ms[k] * K::w(0.0, hk);
      drho_dh = ms[k] * K::dw_dh(0.0, hk);
      const double support = K::support(hk);
      for (std::size_t e = 0; e < nb.size(); ++e) {
        if (r[e] >= support) continue;
        rho_s += ms[nb[e]] * K::w(r[e], hk);
        drho_dh += ms[nb[e]] * K::dw_dh(r[e], hk);
        ++pairs;
      }
    };
    double hk = h[i], rho_s = 0, drho_dh = 0;
    int it = 0;
    bool done = false;
    for (; it < max_iterations && !done; ++it) {
      evaluate(hk, rho_s, drho_dh);
      const double rho_h = ms[k] * std::pow(eta / hk, D);
      const double f = rho_s - rho_h, df = drho_dh + D * rho_h / hk;
      double next = df > 0 ? hk - f / df : 0.0;
      // Newton leaving [0.8 h, 1.25 h] (or a non-positive slope): the fixed-point step h = eta (m / rho)^(1/D).
      if (!(next > 0.8 * hk && next < 1.25 * hk)) next = eta * std::pow(ms[k] / rho_s, 1.0 / D);
      next = std::clamp(next, 0.5 * hk, 2.0 * hk);
      if (next > h_max) {
        needs_reach = true;
        ++beyond;
        reach[i] = 1.25 * K::support(next);
        next = h_max;
        hk = next;
        break;
      }
      done = std::abs(next - hk) < tolerance * hk;
      hk = next;
    }
    if (!done && !needs_reach) converged = false;
    evaluate(hk, rho_s, drho_dh);
    h[i] = hk;
    rho[i] = rho_s;
    iterations = std::max(iterations, it);
    widest = std::max(widest, reach[i]);
  }
  result.pairs = pairs;
  result.iterations = iterations;
  result.needs_reach = beyond > 0;
  result.particles_beyond = beyond;
  result.reach = widest;
  result.converged = converged;
  return result;
}

template <class S, int D, bool kCorrected>
long continuity_impl(const NeighbourList<D>& list, std::span<const Vec<D>> x, std::span<const Vec<D>> u,
                     std::span<const double> m, std::span<const double> rho, std::span<const double> h,
                     std::span<double> drho_dt) {
  using Matrix = Eigen::Matrix<double, D, D>;
  const auto order = list.order();
  const int n = static_cast<int>(order.size());
  const auto xs = gather(x, order);
  const auto us = gather(u, order);
  const auto ms = gather(m, order);
  const auto hs = gather_h(h, order);
  const auto& box = list.box();
  long pairs = 0;
#pragma omp parallel for schedule(static) reduction(+ : pairs) if (worth_threads(n))
  for (int k = 0; k < n; ++k) {
    const ScaledKernel<S, D> kernel(hs[k]);
    const double s2 = kernel.support_squared();
    Matrix moment = Matrix::Zero(), g_u = Matrix::Zero();
    double rate = 0;
    for (int k2 : list.neighbours(k)) {
      const Vec<D> d = box.minimum_image(xs[k] - xs[k2]);  // x_i - x_j
      const double r2 = squared_norm<D>(d);
      if (!(r2 < s2) || r2 == 0.0) continue;
      const double r = std::sqrt(r2);
      const Vec<D> grad = (kernel.dw_dr(r) / r) * d;  // grad_i W_ij
      const Vec<D> du = us[k] - us[k2];
      if constexpr (kCorrected) {
        moment.noalias() -= ms[k2] * grad * d.transpose();  // m_j grad W (x_j - x_i)^T
        g_u.noalias() += ms[k2] * grad * du.transpose();
      } else {
        rate += ms[k2] * du.dot(grad);
      }
      ++pairs;
    }
    if constexpr (kCorrected) {
      const double scale = moment.trace() / D;
      const double det = moment.determinant();
      if (scale > 0 && det > 1e-6 * std::pow(scale, D)) rate = rho[order[k]] * (moment.inverse() * g_u).trace();
      else rate = g_u.trace();
    }
    drho_dt[order[k]] = rate;
  }
  return pairs;
}

template <class S, int D>
long shepard_impl(const CellList<D>& cells, std::span<const double> m, std::span<const double> h,
                  std::span<const double> rho, std::span<double> filtered) {
  const auto order = cells.order();
  const auto ms = gather(m, order), rs = gather(rho, order), hs = gather_h(h, order);
  std::vector<double> volumes(ms.size()), numerator(ms.size());
  for (std::size_t k = 0; k < ms.size(); ++k) volumes[k] = ms[k] / rs[k];
  const long pairs = kernel_sums<S, D>(hs, ms, cell_candidates(cells), [&](int k, double v) { numerator[k] = v; });
  kernel_sums<S, D>(hs, volumes, cell_candidates(cells), [&](int k, double v) { filtered[order[k]] = numerator[k] / v; });
  return pairs;
}

}  // namespace

template <int D>
long summation_density(KernelKind kernel, const CellList<D>& cells, std::span<const double> m,
                       std::span<const double> h, std::span<double> rho) {
  return with_kernel(kernel, [&](auto s) { return summation_cells<decltype(s), D>(cells, m, h, rho); });
}

template <int D>
long summation_density(KernelKind kernel, const NeighbourList<D>& list, std::span<const Vec<D>> x,
                       std::span<const double> m, std::span<const double> h, std::span<double> rho) {
  return with_kernel(kernel, [&](auto s) { return summation_list<decltype(s), D>(list, x, m, h, rho); });
}

template <int D>
VariableHResult variable_h_summation(KernelKind kernel, const NeighbourList<D>& list, std::span<double> reach,
                                     std::span<const Vec<D>> x, std::span<const double> m, double eta,
                                     double tolerance, int max_iterations, std::span<double> h,
                                     std::span<double> rho) {
  return with_kernel(kernel, [&](auto s) {
    return variable_h_impl<decltype(s), D>(list, reach, x, m, eta, tolerance, max_iterations, h, rho);
  });
}

template <int D>
long continuity_rate(KernelKind kernel, bool corrected, const NeighbourList<D>& list, std::span<const Vec<D>> x,
                     std::span<const Vec<D>> u, std::span<const double> m, std::span<const double> rho,
                     std::span<const double> h, std::span<double> drho_dt) {
  return with_kernel(kernel, [&](auto s) {
    using S = decltype(s);
    return corrected ? continuity_impl<S, D, true>(list, x, u, m, rho, h, drho_dt)
                     : continuity_impl<S, D, false>(list, x, u, m, rho, h, drho_dt);
  });
}

template <int D>
long shepard_filter(KernelKind kernel, const CellList<D>& cells, std::span<const double> m,
                    std::span<const double> h, std::span<const double> rho, std::span<double> filtered) {
  return with_kernel(kernel, [&](auto s) { return shepard_impl<decltype(s), D>(cells, m, h, rho, filtered); });
}

DehnenAlyFit dehnen_aly_fit(KernelKind kernel) {
  switch (kernel) {
    case KernelKind::kWendlandC2: return {0.0294, 0.977};
    case KernelKind::kWendlandC4: return {0.01342, 1.579};
    case KernelKind::kWendlandC6: return {0.0116, 2.236};
    default: break;
  }
  throw std::invalid_argument("the Dehnen & Aly correction is fitted for Wendland kernels only, not " +
                              kernel_name(kernel));
}

double dehnen_aly_epsilon(KernelKind kernel, double h_over_spacing) {
  const DehnenAlyFit fit = dehnen_aly_fit(kernel);
  const double support = 2.0 * h_over_spacing;  // H / Delta: every Wendland kernel here has support 2h
  const double n_h = 4.0 * std::numbers::pi / 3.0 * support * support * support;
  return fit.eps100 * std::pow(n_h / 100.0, -fit.alpha);
}

template <int D>
void dehnen_aly_correction(KernelKind kernel, double h_over_spacing, std::span<const double> m,
                           std::span<const double> h, std::span<double> rho) {
  if constexpr (D != 3) {
    throw std::invalid_argument("the Dehnen & Aly correction is fitted in 3D only");
  } else {
    const double eps = dehnen_aly_epsilon(kernel, h_over_spacing);
    const int n = static_cast<int>(rho.size());
    for (int i = 0; i < n; ++i) rho[i] -= eps * m[i] * kernel_w<3>(kernel, 0.0, h.size() == 1 ? h[0] : h[i]);
  }
}

#define MASSLAB_INSTANTIATE(D)                                                                               \
  template long summation_density<D>(KernelKind, const CellList<D>&, std::span<const double>,                \
                                     std::span<const double>, std::span<double>);                            \
  template long summation_density<D>(KernelKind, const NeighbourList<D>&, std::span<const Vec<D>>,           \
                                     std::span<const double>, std::span<const double>, std::span<double>);   \
  template VariableHResult variable_h_summation<D>(KernelKind, const NeighbourList<D>&, std::span<double>,   \
                                                   std::span<const Vec<D>>, std::span<const double>, double, \
                                                   double, int, std::span<double>, std::span<double>);       \
  template long continuity_rate<D>(KernelKind, bool, const NeighbourList<D>&, std::span<const Vec<D>>,       \
                                   std::span<const Vec<D>>, std::span<const double>,                         \
                                   std::span<const double>, std::span<const double>, std::span<double>);     \
  template long shepard_filter<D>(KernelKind, const CellList<D>&, std::span<const double>,                   \
                                  std::span<const double>, std::span<const double>, std::span<double>);      \
  template void dehnen_aly_correction<D>(KernelKind, double, std::span<const double>,                        \
                                         std::span<const double>, std::span<double>);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

}  // namespace masslab::sph
