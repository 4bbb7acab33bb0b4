// A long 1D row is swept in segments (fv::FluxDivergence::kSegmentCells) so that 1D runs use every thread.
// The segments must change nothing: L and the outflow rate are bit for bit those of the same row swept whole
// (a 2D grid of one row, u = (u, 0), which never segments), periodic and inflow/outflow; and a fused SSPRK3 run
// gives the same bits on 1 and 2 threads.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <vector>

#include "core/butcher_tableau.hpp"
#include "fv/flux_divergence.hpp"
#include "fv/fused_runge_kutta.hpp"
#include "fv/scheme.hpp"

using namespace masslab;
using core::Boundary;
using core::Vec;

namespace {

constexpr int kCells = 3 * fv::FluxDivergence<1>::kSegmentCells + 5;  // three segments, uneven

template <int D>
core::VelocityField<D> uniform_x(double u) {
  core::VelocityField<D> v;
  v.u = [u](const Vec<D>&, double) {
    Vec<D> w = Vec<D>::Zero();
    w[0] = u;
    return w;
  };
  v.div = [](const Vec<D>&, double) { return 0.0; };
  v.uniform = true;
  return v;
}

double profile(int i) {
  const double x = (i + 0.5) / kCells;
  return (x > 0.3 && x < 0.6 ? 1.0 : 0.1) + 0.5 * std::sin(6 * M_PI * x);
}

template <int D>
core::Box<D> box(bool open) {
  core::Box<D> b;
  for (int a = 0; a < D; ++a) b.boundary[a] = {Boundary::kPeriodic, Boundary::kPeriodic};
  if (open) b.boundary[0] = {Boundary::kInflow, Boundary::kOutflow};
  b.lo = Vec<D>::Zero();
  b.hi = Vec<D>::Ones();
  return b;
}

}  // namespace

TEST_CASE("A segmented 1D sweep gives the bits of the same row swept whole", "[unit][sweep][segments]") {
  std::vector<double> q(kCells);
  for (int i = 0; i < kCells; ++i) q[i] = profile(i);
  core::Index<1> n1{kCells};
  core::Index<2> n2{kCells, 1};
  const core::Grid<1> g1(Vec<1>::Zero(), Vec<1>::Ones(), n1);
  const core::Grid<2> g2(Vec<2>::Zero(), Vec<2>::Ones(), n2);
  for (const bool open : {false, true})
    for (const char* scheme : {"donor", "plm-mc", "weno5z"}) {
      INFO(scheme << (open ? " open" : " periodic"));
      auto in1 = [](const Vec<1>&, const Vec<1>&, double) { return 0.75; };
      auto in2 = [](const Vec<2>&, const Vec<2>&, double) { return 0.75; };
      fv::FluxDivergence<1> op1(g1, box<1>(open), uniform_x<1>(1.3), fv::scheme_info(scheme), in1);
      fv::FluxDivergence<2> op2(g2, box<2>(open), uniform_x<2>(1.3), fv::scheme_info(scheme), in2);
      std::vector<double> d1(kCells + 1), d2(kCells + 1);
      op1(0.0, q, d1);
      op2(0.0, q, d2);
      CHECK(std::memcmp(d1.data(), d2.data(), sizeof(double) * d1.size()) == 0);
      if (open) CHECK(d1.back() != 0.0);  // the outflow rate is a real number here, and the same
    }
}

TEST_CASE("A segmented 1D run is bit-identical on 1 and 2 threads", "[unit][sweep][segments]") {
  std::vector<double> q0(kCells);
  for (int i = 0; i < kCells; ++i) q0[i] = profile(i);
  core::Index<1> n1{kCells};
  const core::Grid<1> g1(Vec<1>::Zero(), Vec<1>::Ones(), n1);
  auto inflow = [](const Vec<1>&, const Vec<1>&, double t) { return 0.75 + t; };
  const int threads = omp_get_max_threads();
  for (const char* integrator : {"ssprk3", "rk4"}) {
    INFO(integrator);
    std::vector<std::vector<double>> result;
    std::vector<double> outflow;
    for (const int t : {1, 2}) {
      omp_set_num_threads(t);
      fv::FluxDivergence<1> op(g1, box<1>(true), uniform_x<1>(1.0), fv::scheme_info("weno5z"), inflow);
      fv::FusedRungeKutta<1> rk(core::butcher_tableau(integrator), op);
      rk.load(q0, 0.0);
      const double dt = 0.4 / kCells;
      for (int s = 0; s < 20; ++s) rk.step(s * dt, dt);
      std::vector<double> q(kCells);
      rk.store(q);
      result.push_back(q);
      outflow.push_back(rk.outflow());
    }
    omp_set_num_threads(threads);
    CHECK(std::memcmp(result[0].data(), result[1].data(), sizeof(double) * kCells) == 0);
    CHECK(outflow[0] == outflow[1]);
    CHECK(result[0] != q0);
  }
}
