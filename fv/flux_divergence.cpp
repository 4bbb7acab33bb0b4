// FluxDivergence: ghost filling, face velocities and the per-pencil flux sweep.
#include "fv/flux_divergence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/summation.hpp"

namespace masslab::fv {

using core::Boundary;
using core::Index;
using core::Vec;

template <int D>
FluxDivergence<D>::FluxDivergence(const core::Grid<D>& grid, const core::Box<D>& box,
                                  const core::VelocityField<D>& velocity, const SchemeInfo& scheme, InflowData inflow)
    : grid_(grid.with_ghost(scheme.ghost())), box_(box), velocity_(velocity), scheme_(scheme),
      inflow_(std::move(inflow)), face_time_(std::numeric_limits<double>::quiet_NaN()) {
  std::ptrdiff_t s = 1;
  int longest = 0;
  for (int a = 0; a < D; ++a) {
    interior_stride_[a] = s;
    s *= grid_.cells(a);
    longest = std::max(longest, grid_.cells(a));
  }
  for (int a = 0; a < D; ++a) {
    pencils_[a] = static_cast<int>(grid_.interior_size() / grid_.cells(a));
    const bool wall = box_.boundary[a][0] == Boundary::kWall || box_.boundary[a][1] == Boundary::kWall;
    uniform_axis_[a] = velocity_.uniform && !wall;
    if (!uniform_axis_[a]) face_u_[a].resize(static_cast<std::size_t>(pencils_[a]) * (grid_.cells(a) + 1));
  }
  const int degree = scheme.radius == 0 ? 0 : (scheme.radius == 1 ? 1 : 4);
  for (int k = 1; k <= grid_.ghost(); ++k) {
    // Lagrange weights in the cell index: interior cell j (0 = next to the boundary) sits at s = j, ghost k at -k.
    std::vector<double> w(degree + 1);
    for (int j = 0; j <= degree; ++j) {
      double l = 1.0;
      for (int m = 0; m <= degree; ++m)
        if (m != j) l *= static_cast<double>(-k - m) / (j - m);
      w[j] = l;
    }
    outflow_weights_.push_back(std::move(w));
  }
  q_.assign(grid_.padded_size(), 0.0);
  pencil_.assign(longest + 2 * grid_.ghost(), 0.0);
  flux_.assign(longest + 1, 0.0);
  update_face_velocities(0.0);
  faces_fixed_ = velocity_.steady;
}

template <int D>
std::ptrdiff_t FluxDivergence<D>::interior_offset(const Index<D>& i) const {
  std::ptrdiff_t o = 0;
  for (int a = 0; a < D; ++a) o += i[a] * interior_stride_[a];
  return o;
}

template <int D>
template <class F>
void FluxDivergence<D>::for_each_pencil(int axis, F&& f) const {
  Index<D> i{};
  for (int p = 0; p < pencils_[axis]; ++p) {
    f(p, static_cast<const Index<D>&>(i));
    for (int b = 0; b < D; ++b) {  // next combination of the other axes, x fastest
      if (b == axis) continue;
      if (++i[b] < grid_.cells(b)) break;
      i[b] = 0;
    }
  }
}

template <int D>
void FluxDivergence<D>::update_face_velocities(double t) {
  if (faces_fixed_ || t == face_time_) return;
  face_time_ = t;
  const Vec<D> probe = 0.5 * (box_.lo + box_.hi);
  for (int a = 0; a < D; ++a) {
    if (uniform_axis_[a]) {
      uniform_u_[a] = velocity_.u(probe, t)[a];
      active_[a] = uniform_u_[a] != 0.0;
      continue;
    }
    const int n = grid_.cells(a);
    bool any = false;
    for_each_pencil(a, [&](int p, const Index<D>& first) {
      double* uf = &face_u_[a][static_cast<std::size_t>(p) * (n + 1)];
      Vec<D> x = grid_.center(first);
      for (int f = 0; f <= n; ++f) {
        x[a] = grid_.lo()[a] + f * grid_.dx()[a];
        uf[f] = velocity_.u(x, t)[a];
      }
      if (box_.boundary[a][0] == Boundary::kWall) uf[0] = 0.0;
      if (box_.boundary[a][1] == Boundary::kWall) uf[n] = 0.0;
      any = any || std::any_of(uf, uf + n + 1, [](double u) { return u != 0.0; });
    });
    active_[a] = any || !velocity_.steady;
  }
}

template <int D>
double FluxDivergence<D>::signal_rate(double t) {
  update_face_velocities(t);
  double rate = 0.0;
  for (int a = 0; a < D; ++a) {
    double m = 0.0;
    if (uniform_axis_[a]) m = std::abs(uniform_u_[a]);
    else
      for (double u : face_u_[a]) m = std::max(m, std::abs(u));
    rate += m / grid_.dx()[a];
  }
  return rate;
}

template <int D>
void FluxDivergence<D>::fill_ghosts(int a, double t) {
  const int n = grid_.cells(a), g = grid_.ghost();
  const std::ptrdiff_t s = grid_.stride(a);
  for_each_pencil(a, [&](int p, const Index<D>& first) {
    double* q = q_.data() + grid_.offset(first);
    const double* uf = uniform_axis_[a] ? nullptr : &face_u_[a][static_cast<std::size_t>(p) * (n + 1)];
    for (int side = 0; side < 2; ++side) {
      Boundary kind = box_.boundary[a][side];
      const double u_boundary = uf ? uf[side ? n : 0] : uniform_u_[a];
      if (kind == Boundary::kInflowOutflow)
        kind = (side == 0 ? u_boundary > 0 : u_boundary < 0) ? Boundary::kInflow : Boundary::kOutflow;
      for (int k = 1; k <= g; ++k) {
        const int ghost = side == 0 ? -k : n - 1 + k;
        double& v = q[ghost * s];
        switch (kind) {
          case Boundary::kPeriodic: v = q[(side == 0 ? n - k : k - 1) * s]; break;
          case Boundary::kOutflow: {
            const auto& w = outflow_weights_[k - 1];
            double sum = 0.0;
            for (std::size_t j = 0; j < w.size(); ++j)
              sum += w[j] * q[(side == 0 ? static_cast<int>(j) : n - 1 - static_cast<int>(j)) * s];
            v = sum;
            break;
          }
          case Boundary::kWall: v = q[(side == 0 ? k - 1 : n - k) * s]; break;  // mirror
          case Boundary::kInflow: {
            Index<D> cell = first;
            cell[a] = ghost;
            const Vec<D> lo = grid_.cell_lo(cell);
            v = inflow_(lo, lo + grid_.dx(), t);
            break;
          }
          case Boundary::kInflowOutflow: break;  // resolved above
        }
      }
    }
  });
}

template <int D>
void FluxDivergence<D>::operator()(double t, std::span<const double> y, std::span<double> dydt) {
  const int n0 = grid_.cells(0);
  for_each_pencil(0, [&](int, const Index<D>& first) {
    std::copy_n(y.data() + interior_offset(first), n0, q_.data() + grid_.offset(first));
  });
  update_face_velocities(t);
  std::fill(dydt.begin(), dydt.end(), 0.0);
  const bool track_outflow = dydt.size() > grid_.interior_size();
  core::NeumaierSum outflow;
  const int g = grid_.ghost();
  for (int a = 0; a < D; ++a) {
    if (!active_[a]) continue;
    fill_ghosts(a, t);
    const int n = grid_.cells(a);
    const std::ptrdiff_t s = grid_.stride(a), is = interior_stride_[a];
    const double inv_dx = 1.0 / grid_.dx()[a];
    for_each_pencil(a, [&](int p, const Index<D>& first) {
      const double* q = q_.data() + grid_.offset(first);
      if (a != 0) {  // gather a strided pencil so the kernel always reads contiguous memory
        for (int k = -g; k < n + g; ++k) pencil_[k + g] = q[k * s];
        q = pencil_.data() + g;
      }
      const double* uf = uniform_axis_[a] ? nullptr : &face_u_[a][static_cast<std::size_t>(p) * (n + 1)];
      scheme_.fluxes(q, n, uf, uniform_u_[a], flux_.data());
      if (track_outflow && !box_.periodic(a)) outflow.add((flux_[n] - flux_[0]) * grid_.face_area(a));
      double* d = dydt.data() + interior_offset(first);
      const double* F = flux_.data();
      if (is == 1) {
        for (int k = 0; k < n; ++k) d[k] -= (F[k + 1] - F[k]) * inv_dx;
      } else {
        for (int k = 0; k < n; ++k) d[k * is] -= (F[k + 1] - F[k]) * inv_dx;
      }
    });
  }
  if (track_outflow) dydt[grid_.interior_size()] = outflow.value();
}

template class FluxDivergence<1>;
template class FluxDivergence<2>;
template class FluxDivergence<3>;

}  // namespace masslab::fv
