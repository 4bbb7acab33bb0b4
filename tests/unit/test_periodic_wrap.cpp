// sph::PeriodicWrap against core::Box::wrap_coordinate, bit for bit: coordinates inside, on lo and hi, one
// ulp outside (where lo + d + l rounds up to hi), several lengths outside on either side, on periodic and
// open axes, in 1, 2 and 3 dimensions and in spans that end inside a chunk.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "core/box.hpp"
#include "sph/periodic_wrap.hpp"

using namespace masslab;

TEMPLATE_TEST_CASE_SIG("The vectorised periodic wrap gives Box::wrap's bits", "[unit][sph][wrap]",
                       ((int D), D), 1, 2, 3) {
  core::Box<D> box;
  for (int a = 0; a < D; ++a) {
    box.lo[a] = -0.3 + 0.1 * a;
    box.hi[a] = 0.7 + 0.45 * a;
  }
  if (D > 1)
    box.boundary[1] = {core::Boundary::kInflowOutflow, core::Boundary::kInflowOutflow};  // left as it is
  const sph::PeriodicWrap<D> wrap(box);
  std::mt19937_64 random(7);
  std::vector<double> x;
  for (int a = 0; a < D; ++a) {
    const double lo = box.lo[a], hi = box.hi[a], l = box.length(a);
    const double inf = std::numeric_limits<double>::infinity();
    for (const double v : {lo, hi, std::nextafter(hi, -inf), std::nextafter(lo, -inf),
                           std::nextafter(lo, inf), std::nextafter(hi, inf), lo - 1e-17, lo - l, hi + l,
                           lo - 3.25 * l, hi + 2.5 * l, lo + 0.5 * l, -1e-300, 0.0})
      x.push_back(v);
  }
  std::uniform_real_distribution<double> spread(-4.0, 5.0);
  while (x.size() < 67 * D) x.push_back(spread(random));  // a chunk of 64 particles and a part of one
  x.resize(67 * D);
  // Every value at every axis: each particle's coordinates rotated through the axes.
  std::vector<double> all;
  for (int shift = 0; shift < D; ++shift)
    for (std::size_t i = 0; i < x.size(); ++i) all.push_back(x[(i + shift) % x.size()]);
  std::vector<double> expected = all;
  for (std::size_t j = 0; j < expected.size(); ++j) {
    const int a = static_cast<int>(j % D);
    if (box.periodic(a)) expected[j] = box.wrap_coordinate(a, expected[j]);
  }
  std::vector<double> got = all;
  wrap(got);
  long differ = 0, outside = 0;
  for (std::size_t j = 0; j < got.size(); ++j) {
    const int a = static_cast<int>(j % D);
    differ += std::memcmp(&got[j], &expected[j], sizeof(double)) != 0;
    outside += box.periodic(a) && !(got[j] >= box.lo[a] && got[j] < box.hi[a]);
  }
  CHECK(differ == 0);
  CHECK(outside == 0);
}
