// StrongSolver: d rho_i / dt = -(u . grad_h rho)_i - rho_i (div_h u)_i (advective) or -(div_h (rho u))_i
// (conservative) at the points, ghosts per boundary kind, the native Runge-Kutta or ARKODE integrator, CFL
// steps and NaN detection (LeVeque 2002, ch. 4 and 8). The advective form goes over memory once a stage, x-row
// by x-row (StrongOperator::advective_pass); the conservative form pencil by pencil along each axis.
#include "fv/strong_solver.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>

#include "core/butcher_tableau.hpp"
#include "core/grid_solver_state.hpp"
#include "core/make_time_integrator.hpp"
#include "core/parallel_cells.hpp"
#include "core/parallel_exact_sum.hpp"
#include "core/parallel_for.hpp"
#include "core/quadrature.hpp"
#include "core/step_plan.hpp"
#include "core/summation.hpp"
#include "fv/strong_difference.hpp"
#include "fv/strong_stability.hpp"

namespace masslab::fv {

using core::Boundary;
using core::Index;
using core::Vec;

namespace {

template <int D>
Index<D> index_of(const core::Grid<D>& g, std::size_t linear) {
  Index<D> i;
  for (int a = 0; a < D; ++a) {
    i[a] = static_cast<int>(linear % static_cast<std::size_t>(g.cells(a)));
    linear /= static_cast<std::size_t>(g.cells(a));
  }
  return i;
}

// Distance in the interior (ghost-free) storage between neighbours along `axis`, x fastest.
template <int D>
std::ptrdiff_t interior_stride(const core::Grid<D>& g, int axis) {
  std::ptrdiff_t s = 1;
  for (int b = 0; b < axis; ++b) s *= g.cells(b);
  return s;
}

// Whether the axes that carry flow at t = 0 carry it at all times: steady and separable u = g(t) u(x, 0).
template <int D>
bool activity_known(const core::VelocityField<D>& v) {
  return v.steady || static_cast<bool>(v.time_factor);
}

// An axis carries flow when some point has a non-zero velocity component along it (every axis when a general
// time-dependent field may switch one on later).
template <int D>
std::array<bool, D> active_axes(const core::VelocityField<D>& v, const core::Grid<D>& g) {
  std::array<bool, D> active;
  active.fill(!activity_known(v));
  if (!activity_known(v)) return active;
  g.for_each_cell([&](const Index<D>& i) {
    const Vec<D> u = v.u(g.center(i), 0.0);
    for (int a = 0; a < D; ++a) active[a] = active[a] || u[a] != 0.0;
  });
  return active;
}

template <int D>
core::Grid<D> make_grid(const core::Case<D>& c, const std::vector<int>& cells) {
  Index<D> n;
  for (int a = 0; a < D; ++a) n[a] = cells[a];
  return core::Grid<D>(c.box.lo, c.box.hi, n);
}

// Settings, with the resolution override applied and recorded where a later error can name it.
template <int D>
StrongSettings settings_for(const core::Case<D>& c, const core::SolverOptions& o, core::CaseSource& source) {
  StrongSettings s = parse_strong_settings(c, source);
  if (o.resolution) {
    s.cells.assign(D, *o.resolution);
    source.record("strong.cells", {"solver options (resolution override)", std::to_string(*o.resolution)});
  }
  return s;
}

// The stencil must fit on every axis with flow (periodic wrap, extrapolation of the difference's degree).
template <int D>
void check_cells(const core::Case<D>& c, const StrongSettings& s, const core::Grid<D>& grid,
                 const core::CaseSource& source) {
  const StrongDifference d = strong_difference(s.difference);
  const auto active = active_axes(c.velocity, grid);
  for (int a = 0; a < D; ++a)
    if (active[a] && s.cells[a] < d.width)
      source.fail("strong.cells",
                  fmt::format("{} needs at least {} points on each axis with flow (a stencil of {} "
                              "points); axis {} has {}",
                              d.name, d.width, d.width, a, s.cells[a]));
}

// The linear stability limit of (difference, integrator); 0 for ARKODE. Fails on strong.cfl above it.
double check_cfl(const StrongSettings& s, const core::SolverOptions& o, const core::CaseSource& source) {
  if (s.integrator == "arkode") return 0.0;
  const double limit = strong_cfl_limit(s.form, s.difference, core::butcher_tableau(s.integrator));
  if (s.cfl > limit && !s.allow_unstable && !o.allow_unstable && !o.fixed_dt) {
    const std::string why = limit > 0 ? fmt::format("above the linear stability limit {:.4g}", limit)
                                      : std::string("unstable at every CFL number");
    source.fail("strong.cfl", fmt::format("{} of {} with {} (set strong.allow_unstable = true, or "
                                          "--allow-unstable, to run anyway)",
                                          why, s.difference, s.integrator));
  }
  return limit;
}

}  // namespace

// The semi-discrete right-hand side. Point velocities are evaluated once for steady fields, once and scaled
// by g(t) for separable fields, and at every stage time otherwise.
template <int D>
class StrongOperator {
 public:
  StrongOperator(const core::Case<D>& c, const core::Grid<D>& grid, const StrongSettings& s)
      : grid_(grid),
        velocity_(c.velocity),
        exact_(c.exact),
        inflow_value_(c.inflow_value),
        diff_(strong_difference(s.difference)),
        conservative_(s.form == "conservative"),
        analytic_div_(s.form == "advective" && s.divergence == "analytic"),
        size_(grid.interior_size()) {
    mode_ = velocity_.steady ? Mode::kSteady : (velocity_.time_factor ? Mode::kSeparable : Mode::kGeneral);
    for (int k = 1; k <= diff_.reach; ++k) extrapolation_.push_back(extrapolation_weights(diff_.order, k));
    int longest = 1;
    for (int a = 0; a < D; ++a) {
      Axis& ax = axes_[a];
      ax.n = grid.cells(a);
      ax.stride = interior_stride(grid, a);
      ax.pencils = static_cast<long>(size_ / static_cast<std::size_t>(ax.n));
      ax.dx = grid.dx()[a];
      ax.area = grid.face_area(a);
      ax.kind = c.box.boundary[a];
      for (int side = 0; side < 2; ++side)
        if (open(ax.kind[side])) {
          ax.ghost_u[side].assign(static_cast<std::size_t>(ax.pencils) * diff_.reach, 0.0);
          ax.face_u[side].assign(ax.pencils, 0.0);
          ax.ghost_rho[side].assign(static_cast<std::size_t>(ax.pencils) * diff_.reach, 0.0);
          ax.inflow[side].assign(ax.pencils, 0);
        }
      ax.rate.assign(ax.pencils, 0.0);
      u_[a].assign(size_, 0.0);
      longest = std::max(longest, ax.n);
    }
    if (analytic_div_) div_.assign(size_, 0.0);
    for (int o = -kStrongReach; o <= kStrongReach; ++o)
      if (diff_.plus[o + kStrongReach] != 0 || diff_.minus[o + kStrongReach] != 0) taps_at_[taps_++] = o;
    line_size_ = longest + 2 * kStrongReach;
    evaluate_velocities(0.0);
    for (int a = 0; a < D; ++a) {
      max_u_[a] = max_abs(u_[a]);
      active_[a] = mode_ == Mode::kGeneral || max_u_[a] > 0;
    }
    // Fields evaluated once whose u_a (or div u) is the same number at every point: the passes use that
    // number instead of reading its array (the same bits; about a third of the memory traffic of a uniform
    // flow).
    if (mode_ != Mode::kGeneral) {
      for (int a = 0; a < D; ++a) uniform_u_[a] = same_everywhere(u_[a]);
      if (analytic_div_) uniform_div_ = same_everywhere(div_);
    }
  }

  // sum over axes of max |u_a| / dx_a at time t.
  double signal_rate(double t) {
    const double scale = std::abs(velocity_scale(t));
    if (mode_ == Mode::kGeneral) {
      evaluate_velocities(t);
      for (int a = 0; a < D; ++a) max_u_[a] = max_abs(u_[a]);
    }
    double rate = 0;
    for (int a = 0; a < D; ++a)
      if (active_[a]) rate += scale * max_u_[a] / axes_[a].dx;
    return rate;
  }

  // y = (rho_0 .. rho_{N-1}, outflow); dydt's last entry is the net outflow rate.
  void operator()(double t, std::span<const double> y, std::span<double> dydt) {
    if (mode_ == Mode::kGeneral) evaluate_velocities(t);
    const double scale = velocity_scale(t);
    const double* rho = y.data();
    double* out = dydt.data();
    const int threads = std::max(1, omp_get_max_threads());
    if (buffers_.size() < static_cast<std::size_t>(threads))
      buffers_.resize(threads, std::vector<double>(5 * static_cast<std::size_t>(line_size_), 0.0));
    if (!conservative_) {
      advective_pass(t, scale, rho, out);
    } else {
      std::fill(out, out + size_, 0.0);
      for (int a = 0; a < D; ++a) {
        if (!active_[a]) continue;
        fill_inflow(a, t, scale);
        core::parallel_for(axes_[a].pencils, static_cast<long>(size_) * diff_.width, [&](long p) {
          line(a, p, scale, rho, out, buffers_[omp_get_thread_num()].data());
        });
      }
    }
    double outflow_rate = 0.0;
    for (int a = 0; a < D; ++a)
      if (active_[a] && axes_[a].kind[0] != Boundary::kPeriodic)
        for (long p = 0; p < axes_[a].pencils; ++p)
          outflow_rate += axes_[a].rate[p];  // axis by axis, in pencil order: thread-independent
    dydt[size_] = outflow_rate;
  }

 private:
  enum class Mode { kSteady, kSeparable, kGeneral };
  struct Axis {
    int n = 1;
    std::ptrdiff_t stride = 1;
    long pencils = 1;
    double dx = 1, area = 1;
    std::array<Boundary, 2> kind{};
    // Open sides only, per pencil: u_a at the ghost points (reach per pencil) and at the boundary face, the
    // inflow ghost densities of this stage, and whether the side is an inflow at this stage.
    std::array<std::vector<double>, 2> ghost_u, face_u, ghost_rho;
    std::array<std::vector<char>, 2> inflow;
    std::vector<double> rate;  // per pencil: net outflow rate through its two boundary faces
    // Open sides of a strided axis (advective_pass): the ghost rows, [k - 1][pencil].
    std::array<std::vector<double>, 2> ghost_row_rho, ghost_row_u;
    std::ptrdiff_t base(long p) const {
      return (p % stride) + (p / stride) * stride * static_cast<std::ptrdiff_t>(n);
    }
  };

  static bool open(Boundary b) {
    return b == Boundary::kInflow || b == Boundary::kOutflow || b == Boundary::kInflowOutflow;
  }

  double velocity_scale(double t) const { return mode_ == Mode::kSeparable ? velocity_.time_factor(t) : 1.0; }

  // max |v_i| (0 for none), on every thread: a maximum does not depend on the order.
  static double max_abs(const std::vector<double>& v) {
    const long n = static_cast<long>(v.size());
    double m = 0;
#pragma omp parallel for schedule(static) reduction(max : m) if (n >= core::kParallelMinimumWork)
    for (long i = 0; i < n; ++i) m = std::max(m, std::abs(v[i]));
    return m;
  }

  // The value of every entry of v, bit for bit (so -0 and +0 differ), or none.
  static std::optional<double> same_everywhere(const std::vector<double>& v) {
    if (v.empty()) return std::nullopt;
    const auto bits = std::bit_cast<std::uint64_t>(v[0]);
    for (double x : v)
      if (std::bit_cast<std::uint64_t>(x) != bits) return std::nullopt;
    return v[0];
  }

  // Index along the axis of ghost k (1..reach) of a side: -k on the lo side, n - 1 + k on the hi side.
  static int ghost_index(const Axis& ax, int side, int k) { return side == 0 ? -k : ax.n - 1 + k; }

  Vec<D> position(const Axis& ax, int a, long p, int j) const {
    Index<D> i = index_of(grid_, static_cast<std::size_t>(ax.base(p)));
    i[a] = j;
    return grid_.center(i);
  }

  // Point velocities (t = 0 for separable fields: the stages scale them by g(t)), div u where analytic, and
  // u_a at the ghosts and boundary faces of the open sides.
  void evaluate_velocities(double t) {
    if (evaluated_at_ && *evaluated_at_ == t) return;
    evaluated_at_ = t;
    // By x-rows in parallel (velocity fields may be called from several threads; each point's value is the
    // same on any thread count): serial, 256^3 points took a second, and a time-dependent field pays it every
    // stage.
    core::parallel_for_cells(grid_, [&](long k, const Index<D>& i) {
      const Vec<D> p = grid_.center(i);
      const Vec<D> u = velocity_.u(p, t);
      for (int a = 0; a < D; ++a) u_[a][k] = u[a];
      if (analytic_div_) div_[k] = velocity_.div(p, t);
    });
    for (int a = 0; a < D; ++a) {
      Axis& ax = axes_[a];
      for (int side = 0; side < 2; ++side) {
        if (!open(ax.kind[side])) continue;
        for (long p = 0; p < ax.pencils; ++p) {
          for (int k = 1; k <= diff_.reach; ++k)
            ax.ghost_u[side][p * diff_.reach + k - 1] =
                velocity_.u(position(ax, a, p, ghost_index(ax, side, k)), t)[a];
          Vec<D> face = position(ax, a, p, 0);
          face[a] = side == 0 ? grid_.lo()[a] : grid_.hi()[a];
          ax.face_u[side][p] = velocity_.u(face, t)[a];
        }
      }
    }
  }

  // Which open sides are inflows at this stage (inflow-outflow: by the sign of u . n at the boundary face),
  // and their ghost densities: the given inflow value or the exact solution at the ghost points.
  void fill_inflow(int a, double t, double scale) {
    Axis& ax = axes_[a];
    for (int side = 0; side < 2; ++side) {
      if (!open(ax.kind[side])) continue;
      for (long p = 0; p < ax.pencils; ++p) {
        const double un = (side == 0 ? -1.0 : 1.0) * scale * ax.face_u[side][p];  // outward normal velocity
        const bool in =
            ax.kind[side] == Boundary::kInflow || (ax.kind[side] == Boundary::kInflowOutflow && un < 0);
        ax.inflow[side][p] = in;
        if (!in) continue;
        for (int k = 1; k <= diff_.reach; ++k)
          ax.ghost_rho[side][p * diff_.reach + k - 1] =
              inflow_value_ ? *inflow_value_ : exact_(position(ax, a, p, ghost_index(ax, side, k)), t);
      }
    }
  }

  // The ghosts of pencil p's line, r[j] and v[j] for j = -R .. -1 and n .. n + R - 1, from its points
  // r[0 .. n-1] and v[0 .. n-1]: periodic copy, wall mirror, inflow values, outflow extrapolation; zero
  // beyond the difference's reach (weight 0).
  void fill_ghosts(const Axis& ax, long p, double scale, double* r, double* v) const {
    const int n = ax.n, R = kStrongReach, g = diff_.reach;
    for (int k = g + 1; k <= R; ++k) r[-k] = v[-k] = r[n - 1 + k] = v[n - 1 + k] = 0.0;
    for (int side = 0; side < 2; ++side) {
      for (int k = 1; k <= g; ++k) {
        const int gi = ghost_index(ax, side, k);
        switch (ax.kind[side]) {
          case Boundary::kPeriodic: {
            const int src = side == 0 ? n - k : k - 1;
            r[gi] = r[src], v[gi] = v[src];
            break;
          }
          case Boundary::kWall: {  // mirror: rho even, normal velocity odd
            const int src = side == 0 ? k - 1 : n - k;
            r[gi] = r[src], v[gi] = -v[src];
            break;
          }
          default: {
            const std::size_t slot = static_cast<std::size_t>(p) * g + k - 1;
            if (ax.inflow[side][p]) {
              r[gi] = ax.ghost_rho[side][slot];
            } else {  // outflow: extrapolation of the difference's degree from the side's points
              const auto& e = extrapolation_[k - 1];
              double x = 0;
              for (std::size_t j = 0; j < e.size(); ++j)
                x += e[j] * r[side == 0 ? static_cast<int>(j) : n - 1 - static_cast<int>(j)];
              r[gi] = x;
            }
            v[gi] = scale * ax.ghost_u[side][slot];
          }
        }
      }
    }
  }

  // A row of a strided axis: the `stride` points of one index j along it and one outer index, adjacent in
  // memory. Each point of the difference's stencil is a whole row: an interior row of rho and u_a, or a ghost
  // row (periodic: the row it copies; wall: the mirror row with -u; open sides: rows made by ghost_rows()).
  // v = factor u, which gives line()'s bits: -(scale u) = (-scale) u exactly.
  struct RowRef {
    const double* rho;
    const double* u;
    double factor;
  };

  // The ghost rows of the open sides of a strided axis, for all pencils (index p): the inflow values or the
  // outflow extrapolation of fill_ghosts(), row by row; u_a at the ghost points as stored.
  void ghost_rows(Axis& ax, const double* rho) {
    const int n = ax.n, g = diff_.reach;
    const std::ptrdiff_t s = ax.stride;
    for (int side = 0; side < 2; ++side) {
      if (!open(ax.kind[side])) continue;
      ax.ghost_row_rho[side].resize(static_cast<std::size_t>(ax.pencils) * g);
      ax.ghost_row_u[side].resize(static_cast<std::size_t>(ax.pencils) * g);
      for (int k = 1; k <= g; ++k) {
        double* gr = ax.ghost_row_rho[side].data() + static_cast<std::size_t>(k - 1) * ax.pencils;
        double* gu = ax.ghost_row_u[side].data() + static_cast<std::size_t>(k - 1) * ax.pencils;
        const auto& e = extrapolation_[k - 1];
        for (long p = 0; p < ax.pencils; ++p) {
          const std::size_t slot = static_cast<std::size_t>(p) * g + k - 1;
          gu[p] = ax.ghost_u[side][slot];
          if (ax.inflow[side][p]) {
            gr[p] = ax.ghost_rho[side][slot];
            continue;
          }
          const std::ptrdiff_t base = ax.base(p);
          double x = 0;
          for (std::size_t j = 0; j < e.size(); ++j)
            x += e[j] * rho[base + (side == 0 ? static_cast<std::ptrdiff_t>(j)
                                              : n - 1 - static_cast<std::ptrdiff_t>(j)) *
                                       s];
          gr[p] = x;
        }
      }
    }
  }

  // The row of index j (-reach .. n + reach - 1, reach the difference's: open sides have no ghost row beyond
  // it) along a strided axis for outer index `outer`.
  RowRef row_ref(const Axis& ax, long outer, int j, double scale, const double* rho, const double* u) const {
    const int n = ax.n;
    const std::ptrdiff_t s = ax.stride, first = outer * s * n;  // the outer index's first point
    if (j >= 0 && j < n) return {rho + first + j * s, u + first + j * s, scale};
    const int side = j < 0 ? 0 : 1, k = j < 0 ? -j : j - n + 1;
    switch (ax.kind[side]) {
      case Boundary::kPeriodic: {
        const int src = side == 0 ? n - k : k - 1;
        return {rho + first + src * s, u + first + src * s, scale};
      }
      case Boundary::kWall: {
        const int src = side == 0 ? k - 1 : n - k;
        return {rho + first + src * s, u + first + src * s, -scale};
      }
      default: {
        const std::size_t at =
            static_cast<std::size_t>(k - 1) * ax.pencils + static_cast<std::size_t>(outer * s);
        return {ax.ghost_row_rho[side].data() + at, ax.ghost_row_u[side].data() + at, scale};
      }
    }
  }

  // The advective rates of m points into out[i * out_stride], by the arithmetic of the rate at a point:
  // dr = sum_o d[o] r_{j+o} with d = plus where v_j >= 0 and minus elsewhere (both formed, the one for the
  // sign taken, so that the points vectorise), over the offsets where plus or minus has a non-zero weight
  // (taps_at_): a zero weight adds +-0, which changes no finite sum (the sums start at +0). rows[t] holds the
  // points at offset taps_at_[t], v = factor u; centre the points themselves, v_j = scale u_j; centre_u: u_j
  // where it is one number at every point (centre.u is then not read; analytic divergence only).
  template <int kTaps>
  void rates_of_taps(const std::array<RowRef, 2 * kStrongReach + 1>& rows, const RowRef& centre, double scale,
                     long m, double* out, std::ptrdiff_t out_stride, double inv_dx,
                     std::optional<double> centre_u) const {
    std::array<const double*, kTaps> rp, up;
    std::array<double, kTaps> f, wp, wm;
    for (int t = 0; t < kTaps; ++t) {
      rp[t] = rows[t].rho, up[t] = rows[t].u, f[t] = rows[t].factor;
      wp[t] = diff_.plus[taps_at_[t] + kStrongReach], wm[t] = diff_.minus[taps_at_[t] + kStrongReach];
    }
    const double* rj = centre.rho;
    const double* uj = centre.u;
    // Analytic divergence: v_j d(rho) only, v_j from v_at(i).
    auto advect = [&](auto v_at) {
      for (long i = 0; i < m; ++i) {
        double dr_p = 0, dr_m = 0;
        for (int t = 0; t < kTaps; ++t) {
          dr_p += wp[t] * rp[t][i];
          dr_m += wm[t] * rp[t][i];
        }
        const double v = v_at(i);
        out[i * out_stride] -= (v * (v >= 0 ? dr_p : dr_m)) * inv_dx;
      }
    };
    if (analytic_div_ && centre_u) {  // u_j the same at every point: v_j = scale u_j, one number
      const double v = scale * *centre_u;
      return advect([v](long) { return v; });
    }
    if (analytic_div_) return advect([uj, scale](long i) { return scale * uj[i]; });
    for (long i = 0; i < m; ++i) {
      double dr_p = 0, dr_m = 0, du_p = 0, du_m = 0;
      for (int t = 0; t < kTaps; ++t) {
        dr_p += wp[t] * rp[t][i];
        dr_m += wm[t] * rp[t][i];
        const double vt = f[t] * up[t][i];
        du_p += wp[t] * vt;
        du_m += wm[t] * vt;
      }
      const double v = scale * uj[i];
      const bool right = v >= 0;
      double rate = v * (right ? dr_p : dr_m);
      rate += rj[i] * (right ? du_p : du_m);
      out[i * out_stride] -= rate * inv_dx;
    }
  }

  void rates_of(int taps, const std::array<RowRef, 2 * kStrongReach + 1>& rows, const RowRef& centre,
                double scale, long m, double* out, std::ptrdiff_t out_stride, double inv_dx,
                std::optional<double> centre_u = std::nullopt) const {
    switch (taps) {
      case 1:
        return rates_of_taps<1>(rows, centre, scale, m, out, out_stride, inv_dx, centre_u);
      case 2:
        return rates_of_taps<2>(rows, centre, scale, m, out, out_stride, inv_dx, centre_u);
      case 3:
        return rates_of_taps<3>(rows, centre, scale, m, out, out_stride, inv_dx, centre_u);
      case 4:
        return rates_of_taps<4>(rows, centre, scale, m, out, out_stride, inv_dx, centre_u);
      default:
        return rates_of_taps<5>(rows, centre, scale, m, out, out_stride, inv_dx, centre_u);
    }
  }

  // The advective form in one pass over memory, x-row by x-row: the row's initial value (0, or the analytic
  // -rho (div u) term), then each active axis's rates subtracted in axis order, as separate passes over the
  // axes would subtract them point by point (the same bits, at about a third of the memory traffic). The x
  // part goes through line() (a contiguous pencil); along y and z each stencil point is a whole row of memory
  // (row_ref: interior rows, periodic and mirror rows, the open sides' ghost rows made first). The outflow
  // rates of open y and z sides after, from the rows next to each pencil's two boundary faces.
  void advective_pass(double t, double scale, const double* rho, double* out) {
    for (int a = 0; a < D; ++a) {
      if (!active_[a]) continue;
      fill_inflow(a, t, scale);
      if (a > 0) ghost_rows(axes_[a], rho);
    }
    const int nx = grid_.cells(0);
    const long rows = static_cast<long>(size_) / nx;
    int active = 0;
    for (int a = 0; a < D; ++a) active += active_[a];
    core::parallel_for(rows, static_cast<long>(size_) * diff_.width * std::max(active, 1), [&](long row) {
      const std::ptrdiff_t base = row * nx;
      double* o = out + base;
      if (analytic_div_ && uniform_div_) {
        const double d = *uniform_div_;
        for (int i = 0; i < nx; ++i) o[i] = -rho[base + i] * scale * d;
      } else if (analytic_div_) {
        for (int i = 0; i < nx; ++i) o[i] = -rho[base + i] * scale * div_[base + i];
      } else
        std::fill(o, o + nx, 0.0);
      if (active_[0]) line(0, row, scale, rho, out, buffers_[omp_get_thread_num()].data());
      std::array<int, D> c{};  // the row's index along each axis but x
      long rest = row;
      for (int a = 1; a < D; ++a) {
        c[a] = static_cast<int>(rest % grid_.cells(a));
        rest /= grid_.cells(a);
      }
      for (int a = 1; a < D; ++a) {
        if (!active_[a]) continue;
        const Axis& ax = axes_[a];
        // Within axis a's rows (the `stride` points of one index along a and one outer index): the outer
        // index (axes above a), and where this x-row starts (axes below a).
        long outer = 0, inner = 0;
        for (int b = D - 1; b > a; --b) outer = outer * grid_.cells(b) + c[b];
        for (int b = a - 1; b >= 1; --b) inner = inner * grid_.cells(b) + c[b];
        inner *= nx;
        const double* u = u_[a].data();
        std::array<RowRef, 2 * kStrongReach + 1> refs;
        for (int k = 0; k < taps_; ++k) {
          refs[k] = row_ref(ax, outer, c[a] + taps_at_[k], scale, rho, u);
          refs[k].rho += inner, refs[k].u += inner;
        }
        rates_of(taps_, refs, {rho + base, u + base, scale}, scale, nx, o, 1, 1.0 / ax.dx, uniform_u_[a]);
      }
    });
    for (int a = 1; a < D; ++a)
      if (active_[a] && axes_[a].kind[0] != Boundary::kPeriodic) open_side_rates(a, scale, rho, out);
  }

  // The outflow rate of every pencil of a strided axis with open sides: the point fluxes near the two ends
  // only (the pencil's line filled at rows -R .. R + 1 and n - R - 2 .. n + R - 1, the rest not read; zero
  // beyond the difference's reach, as fill_ghosts() leaves it).
  void open_side_rates(int a, double scale, const double* rho, double* out) {
    Axis& ax = axes_[a];
    const int n = ax.n, R = kStrongReach, g = diff_.reach;
    const double* u = u_[a].data();
    core::parallel_for(ax.pencils, ax.pencils * 8 * R, [&](long p) {
      double* buffer = buffers_[omp_get_thread_num()].data();
      double* r = buffer + R;
      double* v = r + line_size_;
      const long outer = p / ax.stride, inner = p % ax.stride;
      for (int j = -R; j < n + R; ++j) {
        if (j > R + 1 && j < n - R - 2) {
          j = n - R - 3;
          continue;
        }
        if (j < -g || j >= n + g) {  // no ghost row there
          r[j] = v[j] = 0.0;
          continue;
        }
        const RowRef ref = row_ref(ax, outer, j, scale, rho, u);
        r[j] = ref.rho[inner];
        v[j] = ref.factor * ref.u[inner];
      }
      fluxes(ax, p, r, v, buffer, out, ax.base(p), 1.0 / ax.dx, true);
    });
  }

  // One pencil along axis a: copy rho and u_a into a line with ghosts, difference, accumulate into out.
  void line(int a, long p, double scale, const double* rho, double* out, double* buffer) {
    Axis& ax = axes_[a];
    const int n = ax.n, R = kStrongReach;
    const std::ptrdiff_t s = ax.stride, base = ax.base(p);
    double* r = buffer + R;  // r[-R .. n + R)
    double* v = r + line_size_;
    const std::vector<double>& u = u_[a];
    if (uniform_u_[a]) {
      const double va = scale * *uniform_u_[a];
      for (int j = 0; j < n; ++j) r[j] = rho[base + j * s], v[j] = va;
    } else {
      for (int j = 0; j < n; ++j) {
        r[j] = rho[base + j * s];
        v[j] = scale * u[base + j * s];
      }
    }
    fill_ghosts(ax, p, scale, r, v);
    const double inv_dx = 1.0 / ax.dx;
    if (!conservative_) {
      // The rate of point j: v_j dr + r_j du (du: the discrete divergence, unless analytic), dr =
      // sum_o d[o] r_{j+o} and du = sum_o d[o] v_{j+o} with d = plus where v_j >= 0, minus elsewhere.
      RowRef ref{r, v, 1.0};
      std::array<RowRef, 2 * kStrongReach + 1> rows;
      for (int t = 0; t < taps_; ++t) rows[t] = {r + taps_at_[t], v + taps_at_[t], 1.0};
      rates_of(taps_, rows, ref, 1.0, n, out + base, s, inv_dx);
    }
    if (!conservative_ && ax.kind[0] == Boundary::kPeriodic) return;
    fluxes(ax, p, r, v, buffer, out, base, inv_dx);
  }

  // The flux part of pencil p from its line r, v (ghosts filled; buffer as in line()): the conservative
  // form's difference F_{j+1/2} - F_{j-1/2} into out, and on open axes the net outflow rate of the pencil.
  // ends_only: the advective form's outflow rate from a line filled near its ends only (open_side_rates).
  void fluxes(Axis& ax, long p, const double* r, const double* v, double* buffer, double* out,
              std::ptrdiff_t base, double inv_dx, bool ends_only = false) {
    const int n = ax.n, R = kStrongReach;
    const std::ptrdiff_t s = ax.stride;
    double* fp = buffer + R + 2 * line_size_;
    double* fm = fp + line_size_;
    double* face = fm + line_size_;  // face[i] = F_{i+1/2}, i = -1 .. n-1 (conservative form)
    const bool periodic = ax.kind[0] == Boundary::kPeriodic;
    // Fluxes at the points: f = rho u, split f+ = max(u, 0) rho and f- = min(u, 0) rho for the upwind
    // differences (the advective form needs them for the boundary flux only).
    for (int j = -R; j < n + R; ++j) {
      if (ends_only && j > R + 1 && j < n - R - 2) {
        j = n - R - 3;
        continue;
      }
      if (diff_.upwind) {
        fp[j] = std::max(v[j], 0.0) * r[j];
        fm[j] = std::min(v[j], 0.0) * r[j];
      } else {
        fp[j] = v[j] * r[j];
        fm[j] = 0.0;
      }
    }
    // The flux form of the difference: F_{i+1/2} from the point fluxes, then F_{j+1/2} - F_{j-1/2}. Each face
    // value is used by both of its points, so the sum over a periodic line telescopes; applied as derivative
    // weights on f_j, weights such as central4's (1, -8, 0, 8, -1)/12, which do not sum to zero in double, lost
    // mass at round-off growing with N (upwind3: 3e-14 at N = 1024).
    auto face_flux = [&](int i) {
      double f = 0;
      const auto& wp = diff_.face_plus;
      for (std::size_t k = 0; k < wp.weights.size(); ++k)
        f += wp.weights[k] * fp[i + wp.first + static_cast<int>(k)];
      if (diff_.upwind) {
        const auto& wm = diff_.face_minus;
        for (std::size_t k = 0; k < wm.weights.size(); ++k)
          f += wm.weights[k] * fm[i + wm.first + static_cast<int>(k)];
      }
      return f;
    };
    if (conservative_) {
      for (int i = -1; i < n; ++i) face[i] = face_flux(i);
      for (int j = 0; j < n; ++j) out[base + j * s] -= (face[j] - face[j - 1]) * inv_dx;
    }
    if (periodic) return;
    if (!conservative_) face[-1] = face_flux(-1), face[n - 1] = face_flux(n - 1);
    // Net outflow through the pencil's two faces: F_{n-1/2} - F_{-1/2}.
    ax.rate[p] = (face[n - 1] - face[-1]) * ax.area;
  }

  const core::Grid<D>& grid_;
  core::VelocityField<D> velocity_;
  core::ExactSolution<D> exact_;
  std::optional<double> inflow_value_;
  StrongDifference diff_;
  bool conservative_, analytic_div_;
  std::size_t size_;
  Mode mode_ = Mode::kSteady;
  std::array<Axis, D> axes_;
  std::array<std::vector<double>, D> u_;  // u_a at the points
  std::vector<double> div_;               // div u at the points (analytic divergence only)
  std::array<std::optional<double>, D> uniform_u_{};  // u_a where it is one number at every point
  std::optional<double> uniform_div_;                 // div u likewise
  std::array<double, D> max_u_{};
  std::array<bool, D> active_{};
  std::vector<std::vector<double>> extrapolation_;  // [ghost distance - 1][point from the side]
  std::optional<double> evaluated_at_;
  int line_size_ = 0;
  std::vector<std::vector<double>> buffers_;  // per OpenMP thread: r, v, f+, f- lines with ghosts
  // The offsets o = -R..R where diff_.plus or diff_.minus has a non-zero weight, ascending (rates_of).
  std::array<int, 2 * kStrongReach + 1> taps_at_{};
  int taps_ = 0;
};

template <int D>
StrongSolver<D>::StrongSolver(const core::Case<D>& c, const core::SolverOptions& options)
    : source_(c.source),
      settings_(settings_for(c, options, source_)),
      grid_(make_grid(c, settings_.cells)),
      options_(options),
      steady_(c.velocity.steady) {
  for (int a = 0; a < D; ++a) periodic_[a] = c.box.periodic(a);
  check_cells(c, settings_, grid_, source_);
  stability_limit_ = check_cfl(settings_, options_, source_);
  op_ = std::make_unique<StrongOperator<D>>(c, grid_, settings_);

  // The point values of rho0 (profiles may be called from several threads), and the accumulated outflow.
  y_.assign(grid_.interior_size() + 1, 0.0);
  core::parallel_for_cells(grid_, [&](long k, const Index<D>& i) { y_[k] = c.rho0.value(grid_.center(i)); });

  core::IntegratorOptions io;
  io.rtol = settings_.rtol;
  io.atol = settings_.atol;
  io.arkode_table = settings_.arkode_table;
  auto f = [op = op_.get()](double t, std::span<const double> y, std::span<double> dydt) {
    (*op)(t, y, dydt);
  };
  try {
    integrator_ = core::make_time_integrator(settings_.integrator, f, y_.size(), io);
  } catch (const std::invalid_argument& e) {
    source_.fail(settings_.integrator == "arkode" ? "strong.arkode_table" : "strong.integrator", e.what());
  }
}

template <int D>
StrongSolver<D>::~StrongSolver() = default;

template <int D>
long StrongSolver<D>::stage_evaluations() const {
  return evaluations_offset_ + integrator_->rhs_evaluations();
}

template <int D>
void StrongSolver<D>::save_state(std::ostream& out) const {
  core::GridSolverState{y_, integrator_->carried_rounding(), t_, steps_, stage_evaluations(), cfl_used_}.save(
      out, "strong", segment_);
}

template <int D>
void StrongSolver<D>::load_state(std::istream& in) {
  auto s = core::GridSolverState::load(in, "strong", y_.size(), "point values and outflow", segment_);
  y_ = std::move(s.y);
  if (!s.carry.empty()) integrator_->set_carried_rounding(s.carry);
  t_ = s.t;
  steps_ = s.steps;
  evaluations_offset_ = s.evaluations - integrator_->rhs_evaluations();
  cfl_used_ = s.cfl_used;
}

template <int D>
void StrongSolver<D>::advance_to(double t_end) {
  if (t_end < t_) throw std::invalid_argument("StrongSolver::advance_to: time runs forward only");
  if (t_end == t_) return;
  if (integrator_->adaptive()) {
    steps_ += integrator_->evolve(y_, t_, t_end);
    t_ = t_end;
    check_finite();
    if (options_.on_step) options_.on_step(t_);
    return;
  }
  const double cfl = settings_.cfl;
  auto cfl_dt = [&](double t) {
    return core::cfl_step([&](double time) { return op_->signal_rate(time); }, t, t_end, cfl, steady_);
  };
  const bool equal_steps = options_.fixed_dt || steady_;
  core::StepPlan plan = segment_.begin(
      t_, t_end, [&] { return equal_steps ? (options_.fixed_dt ? *options_.fixed_dt : cfl_dt(t_)) : 0.0; });
  while (!plan.done()) {
    const double t = plan.time();
    const double dt = plan.next(plan.planned() ? 0.0 : cfl_dt(t));
    cfl_used_ = std::max(cfl_used_, dt * op_->signal_rate(t));
    integrator_->step(y_, t, dt);
    ++steps_;
    segment_.step_taken();
    t_ = plan.time();
    if (settings_.check_finite) check_finite();
    if (options_.on_step) options_.on_step(t_);
    if (options_.progress && steps_ % 1000 == 0) options_.progress(t_, steps_);
  }
}

template <int D>
void StrongSolver<D>::check_finite() const {
  const auto rho = density();
  // A value is not finite where its exponent bits are all set: an integer test that vectorises (a sum of the
  // values, as before, could also overflow), over blocks on every thread.
  constexpr long kBlock = 4096;
  constexpr std::uint64_t kExponent = 0x7ff0000000000000ULL;
  const long n = static_cast<long>(rho.size()), blocks = (n + kBlock - 1) / kBlock;
  std::vector<char> finite(blocks);
  core::parallel_for(blocks, n, [&](long b) {
    std::uint64_t bad = 0;
    for (long i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i)
      bad |= (std::bit_cast<std::uint64_t>(rho[i]) & kExponent) == kExponent;
    finite[b] = bad == 0;
  });
  if (std::all_of(finite.begin(), finite.end(), [](char f) { return f != 0; })) return;
  std::size_t k = 0;
  while (k < rho.size() && std::isfinite(rho[k])) ++k;
  k = std::min(k, rho.size() - 1);
  const Vec<D> x = grid_.center(index_of(grid_, k));
  std::string where = "point " + std::to_string(k) + " at x = (";
  for (int a = 0; a < D; ++a) where += fmt::format("{}{:.6g}", a ? ", " : "", x[a]);
  throw core::NumericalError(steps_, t_, where + ")", "non-finite density");
}

template <int D>
double StrongSolver<D>::history_mass() const {
  return core::neumaier_sum(density(), grid_.volume());
}

template <int D>
double StrongSolver<D>::mass() const {
  // An exact sum, by x-rows over the threads: the bits of one thread's, on any number of threads.
  const auto rho = density();
  const long nx = grid_.cells(0), rows = static_cast<long>(rho.size()) / nx;
  const auto sums =
      core::parallel_exact_sums<1>(rows, static_cast<long>(rho.size()), [&](long r, const auto& streams) {
        streams[0]->add(rho.subspan(static_cast<std::size_t>(r * nx), static_cast<std::size_t>(nx)));
      });
  return sums[0].value() * grid_.volume();
}

template <int D>
core::Samples<D> StrongSolver<D>::samples() const {
  return core::cell_samples(grid_, density());
}

namespace {

// Per target cell along one axis: the weights w_j with (cell average of the piecewise-cubic interpolant of
// point values f_j) = sum_j w_j f_j. Between the centres x_j and x_{j+1} the interpolant is the Lagrange
// polynomial through the min(4, n) nearest points (j-1 .. j+2, wrapped on a periodic axis, shifted inside
// otherwise); each target cell is split at the centres and each piece integrated by 3-point Gauss-Legendre
// (exact to degree 5).
std::vector<std::vector<std::pair<int, double>>> axis_average_weights(int n, double lo, double h,
                                                                      bool periodic, int cells,
                                                                      double target_lo, double target_h) {
  const core::GaussLegendre rule(3);
  const int m = std::min(4, n);
  std::vector<std::vector<std::pair<int, double>>> out(cells);
  for (int c = 0; c < cells; ++c) {
    const double a = target_lo + c * target_h, b = target_lo + (c + 1) * target_h;
    std::vector<double> cuts{a};
    for (int j = static_cast<int>(std::ceil((a - lo) / h - 0.5)); lo + (j + 0.5) * h < b; ++j)
      if (lo + (j + 0.5) * h > a) cuts.push_back(lo + (j + 0.5) * h);
    cuts.push_back(b);
    std::vector<double> w(n, 0.0);
    for (std::size_t q = 0; q + 1 < cuts.size(); ++q) {
      const double xa = cuts[q], xb = cuts[q + 1];
      if (!(xb > xa)) continue;
      const int piece =
          static_cast<int>(std::floor(((xa + xb) / 2 - lo) / h - 0.5));  // between centres piece, +1
      int first = piece - (m - 1) / 2;
      if (!periodic) first = std::clamp(first, 0, n - m);
      for (int g = 0; g < static_cast<int>(rule.nodes.size()); ++g) {
        const double x = xa + (xb - xa) * (rule.nodes[g] + 1) / 2;
        const double weight = rule.weights[g] * (xb - xa) / 2 / (b - a);
        for (int k = 0; k < m; ++k) {
          double basis = 1.0;
          const double xk = lo + (first + k + 0.5) * h;
          for (int l = 0; l < m; ++l)
            if (l != k) basis *= (x - (lo + (first + l + 0.5) * h)) / (xk - (lo + (first + l + 0.5) * h));
          w[((first + k) % n + n) % n] += weight * basis;
        }
      }
    }
    for (int j = 0; j < n; ++j)
      if (w[j] != 0.0) out[c].push_back({j, w[j]});
  }
  return out;
}

}  // namespace

template <int D>
std::vector<double> StrongSolver<D>::cell_averages(const core::Grid<D>& grid) const {
  std::array<std::vector<std::vector<std::pair<int, double>>>, D> weights;
  for (int a = 0; a < D; ++a) {
    const double length = grid_.hi()[a] - grid_.lo()[a];
    if (std::abs(grid.lo()[a] - grid_.lo()[a]) > 1e-12 * length ||
        std::abs(grid.hi()[a] - grid_.hi()[a]) > 1e-12 * length)
      throw std::invalid_argument("StrongSolver::cell_averages: the grid must cover the solver's box");
    weights[a] = axis_average_weights(grid_.cells(a), grid_.lo()[a], grid_.dx()[a], periodic_[a],
                                      grid.cells(a), grid.lo()[a], grid.dx()[a]);
  }
  const auto rho = density();
  std::array<std::ptrdiff_t, D> stride;
  for (int a = 0; a < D; ++a) stride[a] = interior_stride(grid_, a);
  std::vector<double> out(grid.interior_size());
  // Rows of target cells along x in parallel (x fastest in out); each cell's sum over the tensor product of
  // the per-axis weight lists, axis D-1 outermost, the weight ((1 w_{D-1}) ...) w_0: the same terms in the
  // same order on any number of threads.
  const int nx = grid.cells(0);
  const long rows = static_cast<long>(grid.interior_size()) / nx;
  // Away from the ends of the row every target cell's x list is its neighbour's shifted by one point, term by
  // term: cell x has the terms (x + shift_k, xw[k nx + x]), k = 0 .. L - 1, for x in [x_lo, x_hi). A row then
  // adds term k to all those cells in one contiguous loop over x (that vectorises), in each cell's own order
  // of terms. The cells outside (a few at each end: one-sided or wrapped lists) are summed one by one over
  // their own lists.
  const auto& middle = weights[0][nx / 2];
  const std::size_t L = middle.size();
  std::vector<std::ptrdiff_t> shift(L);
  for (std::size_t k = 0; k < L; ++k) shift[k] = middle[k].first - nx / 2;
  auto shifted = [&](int x) {
    const auto& l = weights[0][x];
    if (l.size() != L) return false;
    for (std::size_t k = 0; k < L; ++k)
      if (l[k].first != x + shift[k]) return false;
    return true;
  };
  int x_lo = nx / 2, x_hi = nx / 2 + 1;
  while (x_lo > 0 && shifted(x_lo - 1)) --x_lo;
  while (x_hi < nx && shifted(x_hi)) ++x_hi;
  std::vector<double> xw(L * nx, 0.0);
  for (int x = x_lo; x < x_hi; ++x)
    for (std::size_t k = 0; k < L; ++k) xw[k * nx + x] = weights[0][x][k].second;
  long terms = 1;
  for (int a = 0; a < D; ++a) terms *= static_cast<long>(weights[a].empty() ? 1 : weights[a][0].size());
  core::parallel_for(rows, static_cast<long>(grid.interior_size()) * terms, [&](long row) {
    Index<D> c{};
    long rest = row;
    for (int a = 1; a < D; ++a) {
      c[a] = static_cast<int>(rest % grid.cells(a));
      rest /= grid.cells(a);
    }
    double* __restrict sum = out.data() + static_cast<std::size_t>(row) * nx;
    // Every (y, z) term of the row in order, as the weight w and the offset of its x-row of points.
    auto for_each_yz = [&](auto&& f) {
      if constexpr (D == 1) {
        f(std::ptrdiff_t{0}, 1.0);
      } else if constexpr (D == 2) {
        for (const auto& [j1, w1] : weights[1][c[1]]) f(j1 * stride[1], 1.0 * w1);
      } else {
        for (const auto& [j2, w2] : weights[2][c[2]])
          for (const auto& [j1, w1] : weights[1][c[1]]) f(j2 * stride[2] + j1 * stride[1], (1.0 * w2) * w1);
      }
    };
    std::fill(sum, sum + nx, 0.0);
    for_each_yz([&](std::ptrdiff_t offset, double w) {
      for (std::size_t k = 0; k < L; ++k) {
        const double* __restrict r = rho.data() + offset + shift[k];
        const double* __restrict wk = xw.data() + k * nx;
        for (int x = x_lo; x < x_hi; ++x) sum[x] += (w * wk[x]) * r[x];
      }
    });
    for (int x = 0; x < nx; ++x) {
      if (x == x_lo) x = x_hi;
      if (x >= nx) break;
      double s = 0;
      for_each_yz([&](std::ptrdiff_t offset, double w) {
        for (const auto& [j, wj] : weights[0][x]) s += (w * wj) * rho[offset + j];
      });
      sum[x] = s;
    }
  });
  return out;
}

template <int D>
std::string StrongSolver<D>::settings() const {
  std::string s = fmt::format("strong {} {}", settings_.form, settings_.difference);
  if (settings_.form == "advective" && settings_.divergence == "discrete") s += " (discrete div u)";
  s += ", " + settings_.integrator;
  if (settings_.integrator == "arkode")
    s += fmt::format(" {} rtol {:g} atol {:g}", settings_.arkode_table, settings_.rtol, settings_.atol);
  else
    s += fmt::format(", CFL {:g}", settings_.cfl);
  return s;
}

template <int D>
double StrongSolver<D>::work() const {
  return static_cast<double>(grid_.interior_size()) * static_cast<double>(stage_evaluations());
}

template <int D>
std::vector<core::SolverExtra> StrongSolver<D>::extras() const {
  std::vector<core::SolverExtra> e{{"cfl_used", cfl_used_}};
  if (settings_.integrator != "arkode") e.push_back({"cfl_stability_limit", stability_limit_});
  return e;
}

template <int D>
std::string StrongSolver<D>::cfl_regime() const {
  if (settings_.integrator == "arkode") return {};
  return cfl_used_ * (1 - 1e-12) > stability_limit_ ? "unstable" : "stable";
}

template <int D>
std::unique_ptr<core::Solver<D>> make_strong_solver(const core::Case<D>& c, const core::SolverOptions& o) {
  if (o.communicator && o.communicator->size() > 1)
    throw core::DistributedUnsupported("The strong form runs on one rank for now (only the finite volumes run on several)");
  return std::make_unique<StrongSolver<D>>(c, o);
}

template <int D>
void validate_strong_settings(const core::Case<D>& c) {
  core::CaseSource source = c.source;
  const StrongSettings s = parse_strong_settings(c, source);
  check_cells(c, s, make_grid(c, s.cells), source);
}

template <int D>
void validate_strong_settings(const core::Case<D>& c, const core::SolverOptions& o) {
  core::CaseSource source = c.source;
  const StrongSettings s = settings_for(c, o, source);
  check_cells(c, s, make_grid(c, s.cells), source);
  check_cfl(s, o, source);
}

#define MASSLAB_STRONG_INSTANTIATE(D)                                                          \
  template class StrongSolver<D>;                                                              \
  template std::unique_ptr<core::Solver<D>> make_strong_solver<D>(const core::Case<D>&,        \
                                                                  const core::SolverOptions&); \
  template void validate_strong_settings<D>(const core::Case<D>&);                             \
  template void validate_strong_settings<D>(const core::Case<D>&, const core::SolverOptions&);
MASSLAB_STRONG_INSTANTIATE(1)
MASSLAB_STRONG_INSTANTIATE(2)
MASSLAB_STRONG_INSTANTIATE(3)
#undef MASSLAB_STRONG_INSTANTIATE

}  // namespace masslab::fv
