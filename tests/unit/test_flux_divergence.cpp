// The weak-form operator: fluxes telescope (sum of dq/dt V is zero on a periodic grid), a constant density stays
// constant under uniform flow, and a profile advected along x, y or z sees the same operator.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numeric>
#include <vector>

#include "core/quadrature.hpp"
#include "core/summation.hpp"
#include "core/velocity.hpp"
#include "fv/flux_divergence.hpp"
#include "fv/fork_choice.hpp"
#include "fv/scheme.hpp"

using namespace masslab;
using core::Vec;

namespace {

template <int D>
core::Box<D> periodic_box() {
  core::Box<D> b;
  for (int a = 0; a < D; ++a) b.boundary[a] = {core::Boundary::kPeriodic, core::Boundary::kPeriodic};
  return b;
}

template <int D>
core::VelocityField<D> compressible_x() {
  core::VelocityField<D> v;
  v.u = [](const Vec<D>& x, double t) {
    Vec<D> u = Vec<D>::Zero();
    u[0] = 2 + std::sin(2 * M_PI * x[0]) * (1 + t);
    return u;
  };
  v.div = [](const Vec<D>&, double) { return 0.0; };
  v.steady = false;
  return v;
}

}  // namespace

TEMPLATE_TEST_CASE_SIG("Fluxes telescope: the total of dq/dt vanishes on a periodic grid for every scheme",
                       "[unit][flux]", ((int D), D), 1, 2, 3) {
  core::Index<D> n;
  n.fill(8);
  n[0] = 16;
  const core::Grid<D> g(Vec<D>::Zero(), Vec<D>::Ones(), n);
  std::vector<double> q(g.interior_size()), d(q.size());
  for (std::size_t k = 0; k < q.size(); ++k) q[k] = 1 + std::sin(0.37 * k) * std::cos(0.11 * k * k);
  for (const auto& name : fv::scheme_names()) {
    INFO(name);
    fv::FluxDivergence<D> op(g, periodic_box<D>(), compressible_x<D>(), fv::scheme_info(name), {});
    op(0.25, q, d);
    double scale = 0;
    for (double v : d) scale += std::abs(v);
    CHECK(std::abs(core::neumaier_sum(d)) <= 1e-14 * scale);
  }
}

TEST_CASE("Uniform flow keeps a constant density constant to the last bit", "[unit][flux]") {
  const core::Grid<1> g(Vec<1>(0.0), Vec<1>(1.0), {32});
  core::VelocityField<1> v;
  v.u = [](const Vec<1>&, double) { return Vec<1>(-0.7); };
  v.div = [](const Vec<1>&, double) { return 0.0; };
  v.uniform = true;
  std::vector<double> q(32, 0.3), d(32);
  for (const auto& name : fv::scheme_names()) {
    fv::FluxDivergence<1> op(g, periodic_box<1>(), v, fv::scheme_info(name), {});
    op(0.0, q, d);
    for (double x : d) CHECK(x == 0.0);
  }
}

TEST_CASE("A 1D profile advected along x, y or z sees bit-identical operators", "[unit][flux]") {
  const int n = 24;
  std::vector<double> line(n);
  for (int i = 0; i < n; ++i) line[i] = std::exp(-std::pow((i + 0.5) / n - 0.4, 2) / 0.02);
  std::vector<double> reference;
  for (int axis = 0; axis < 3; ++axis) {
    core::Index<3> cells{3, 3, 3};
    cells[axis] = n;
    const core::Grid<3> g(Vec<3>::Zero(), Vec<3>::Ones(), cells);
    core::VelocityField<3> v;
    v.u = [axis](const Vec<3>& x, double) {
      Vec<3> u = Vec<3>::Zero();
      u[axis] = 1.5 + 0.5 * std::sin(2 * M_PI * x[axis]);
      return u;
    };
    v.div = [](const Vec<3>&, double) { return 0.0; };
    std::vector<double> q(g.interior_size()), d(q.size());
    g.for_each_cell([&](const core::Index<3>& i) { q[g.offset(i)] = line[i[axis]]; });  // ghost 0: offset = index
    fv::FluxDivergence<3> op(g, periodic_box<3>(), v, fv::scheme_info("weno5z"), {});
    op(0.0, q, d);
    std::vector<double> along;
    core::Index<3> i{1, 1, 1};
    for (i[axis] = 0; i[axis] < n; ++i[axis]) along.push_back(d[g.offset(i)]);
    if (axis == 0) reference = along;
    else
      for (int k = 0; k < n; ++k) {
        INFO("axis " << axis << " cell " << k);
        CHECK(along[k] == reference[k]);  // bit-identical, not approximately equal
      }
  }
}

TEST_CASE("Sparse mode's quiet blocks: one nonzero cell anywhere gives the dense operator's bits",
          "[unit][flux]") {
  // A block of rows whose stencil rows are all zero is passed on without faces (FluxDivergence::sweep_unit);
  // a nonzero cell 3 rows below a block's first row (WENO5's upwind reach for u > 0) or 2 above its last (u <
  // 0) must still reach it. One cell walked over every y and z of a 32^3 grid (blocks of 8 rows here), both
  // signs.
  const core::Grid<3> g(Vec<3>::Zero(), Vec<3>::Ones(), {12, 32, 32});
  for (const double sign : {1.0, -1.0}) {
    core::VelocityField<3> v;
    v.u = [sign](const Vec<3>&, double) { return Vec<3>(0.3, sign * 1.0, sign * 0.7); };
    v.div = [](const Vec<3>&, double) { return 0.0; };
    v.uniform = true;
    fv::FluxDivergence<3> sparse(g, periodic_box<3>(), v, fv::scheme_info("weno5z"), {}, true);
    fv::FluxDivergence<3> dense(g, periodic_box<3>(), v, fv::scheme_info("weno5z"), {}, false);
    std::vector<double> q(g.interior_size(), 0.0), a(q.size()), b(q.size());
    long differing = 0, nonzero = 0;
    for (int z : {0, 5, 10, 13, 21, 31})
      for (int y = 0; y < 32; ++y) {
        const core::Index<3> i{4, y, z};
        std::fill(q.begin(), q.end(), 0.0);
        q[g.offset(i)] = 1.0;  // no ghost layer: offset = index
        sparse(0.0, q, a);
        dense(0.0, q, b);
        // Equal values (a skipped face row's flux is +0 where dense mode's u q may be -0; either adds
        // nothing).
        for (std::size_t k = 0; k < a.size(); ++k) differing += a[k] != b[k];
        for (double d : a) nonzero += d != 0.0;
      }
    INFO("u_y sign " << sign);
    CHECK(differing == 0);
    CHECK(nonzero > 0);
  }
}

TEST_CASE("A timed fork choice keeps the faster way and times both again every period",
          "[unit][flux][threads]") {
  using fv::ForkChoice;
  CHECK_FALSE(ForkChoice(ForkChoice::Mode::kNever).fork());
  CHECK(ForkChoice(ForkChoice::Mode::kAlways).fork());
  // Calls that take `forked` seconds forked and `serial` on one thread; returns how the calls ran.
  // Only the trials' calls read their time: every other call records 0 and must not change the choice.
  auto run = [](ForkChoice& f, long calls, double forked, double serial) {
    std::vector<bool> ways;
    for (long k = 0; k < calls; ++k) {
      const bool fork = f.fork();
      ways.push_back(fork);
      f.record(f.timing() ? (fork ? forked : serial) : 0.0);
    }
    return ways;
  };
  ForkChoice f(ForkChoice::Mode::kTimed);
  CHECK_FALSE(f.timing());  // the first call
  // The untimed first call forks; then a trial alternates, forked first.
  auto ways = run(f, 1 + ForkChoice::kTrials, 2.0, 1.0);
  CHECK(ways[0]);
  for (long k = 0; k < ForkChoice::kTrials; ++k) CHECK(ways[1 + k] == (k % 2 == 0));
  // One thread was faster: kept until the next trial.
  ways = run(f, ForkChoice::kPeriod - ForkChoice::kTrials, 2.0, 1.0);
  CHECK(std::count(ways.begin(), ways.end(), true) == 0);
  // The machine changes: the next trial finds forking faster, and it is kept.
  run(f, ForkChoice::kTrials, 0.5, 1.0);
  ways = run(f, ForkChoice::kPeriod - ForkChoice::kTrials, 0.5, 1.0);
  CHECK(std::count(ways.begin(), ways.end(), false) == 0);
  // The fastest call of each way decides, not the last: one slow forked call among fast ones.
  ForkChoice g(ForkChoice::Mode::kTimed);
  g.record(9.0);  // the first call, untimed
  for (long k = 0; k < ForkChoice::kTrials; ++k) g.record(k == 0 ? 5.0 : (k % 2 == 0 ? 0.9 : 1.0));
  CHECK(g.fork());
}
