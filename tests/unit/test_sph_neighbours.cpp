// Neighbour search (issue 4, acceptance 2): the cell list returns exactly the brute-force neighbour sets on random
// and lattice particles, periodic and not, D = 1, 2, 3; Verlet lists stay complete until half the skin is used.
#include <catch2/catch.hpp>

#include <algorithm>
#include <random>
#include <stdexcept>

#include <omp.h>

#include "sph/cell_sort.hpp"
#include "sph/neighbours.hpp"

using namespace masslab;
using sph::Vec;

namespace {

template <int D>
core::Box<D> test_box(bool periodic) {
  core::Box<D> b;
  const double hi[3] = {1.0, 0.8, 1.3};
  for (int a = 0; a < D; ++a) {
    b.lo[a] = -0.2;
    b.hi[a] = hi[a];
    const auto kind = periodic ? core::Boundary::kPeriodic : core::Boundary::kOutflow;
    b.boundary[a] = {kind, kind};
  }
  return b;
}

template <int D>
std::vector<Vec<D>> random_points(const core::Box<D>& box, int n, unsigned seed) {
  std::mt19937_64 engine(seed);
  std::vector<Vec<D>> x(n);
  for (auto& p : x)
    for (int a = 0; a < D; ++a) {
      // Open axes: some particles outside the box too; periodic axes: inside.
      const double margin = box.periodic(a) ? 0.0 : 0.15;
      p[a] = std::uniform_real_distribution<double>(box.lo[a] - margin, box.hi[a] + margin)(engine);
    }
  return x;
}

template <int D>
std::vector<Vec<D>> lattice_points(const core::Box<D>& box, int per_axis) {
  long total = 1;
  for (int a = 0; a < D; ++a) total *= per_axis;
  std::vector<Vec<D>> x(total);
  for (long i = 0; i < total; ++i) {
    long r = i;
    for (int a = 0; a < D; ++a) {
      x[i][a] = box.lo[a] + (r % per_axis + 0.5) * box.length(a) / per_axis;
      r /= per_axis;
    }
  }
  return x;
}

template <int D>
std::vector<std::vector<int>> verlet_sets(const sph::NeighbourList<D>& list, std::span<const Vec<D>> x,
                                          double radius) {
  std::vector<std::vector<int>> out(x.size());
  const auto order = list.order();
  for (int k = 0; k < static_cast<int>(x.size()); ++k) {
    const int i = order[k];
    for (int k2 : list.neighbours(k)) {
      const int j = order[k2];
      if (sph::squared_norm<D>(list.box().minimum_image(x[i] - x[j])) < radius * radius) out[i].push_back(j);
    }
    std::sort(out[i].begin(), out[i].end());
  }
  return out;
}

}  // namespace

TEMPLATE_TEST_CASE_SIG("The cell list returns exactly the brute-force neighbour sets", "[unit][sph][neighbours]",
                       ((int D), D), 1, 2, 3) {
  const int n_random = D == 1 ? 300 : D == 2 ? 500 : 700;
  const int per_axis = D == 1 ? 60 : D == 2 ? 20 : 9;
  for (bool periodic : {true, false}) {
    const auto box = test_box<D>(periodic);
    const double spacing = box.length(0) / per_axis;
    for (int set = 0; set < 2; ++set) {
      const auto x = set == 0 ? random_points(box, n_random, 11 + D) : lattice_points(box, per_axis);
      // Ordinary radii, a lattice distance exactly (ties), and one above L/3 (one cell, minimum image).
      for (double radius : {0.07, 2.0 * spacing, 0.2, 0.45}) {
        INFO((periodic ? "periodic" : "open") << (set == 0 ? " random" : " lattice") << " radius " << radius);
        sph::CellList<D> cells(box, radius);
        cells.build(x);
        const auto oracle = sph::brute_force_neighbours<D>(box, x, radius);
        CHECK(sph::cell_list_neighbours(cells) == oracle);
        sph::NeighbourList<D> list(box, radius);
        list.build(x);
        CHECK(verlet_sets<D>(list, x, radius) == oracle);
        std::size_t pairs = 0;
        for (const auto& s : oracle) pairs += s.size();
        CHECK(list.pair_count() == pairs);
        if (radius == 0.2 && set == 0) CHECK(pairs > x.size());  // a real test: many neighbours each
      }
    }
  }
}

TEMPLATE_TEST_CASE_SIG("Periodic images: unwrapped positions give the same sets, a radius beyond L/2 is refused",
                       "[unit][sph][neighbours]", ((int D), D), 1, 2, 3) {
  const auto box = test_box<D>(true);
  const auto x = random_points(box, 200, 5);
  std::vector<Vec<D>> shifted = x;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (int a = 0; a < D; ++a) shifted[i][a] += box.length(a) * static_cast<double>(static_cast<int>(i % 5) - 2);
  sph::CellList<D> cells(box, 0.15);
  cells.build(shifted);
  // The oracle sees the same wrapped positions the cell list keeps.
  std::vector<Vec<D>> wrapped(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) wrapped[i] = box.wrap(shifted[i]);
  CHECK(sph::cell_list_neighbours(cells) == sph::brute_force_neighbours<D>(box, wrapped, 0.15));
  CHECK_THROWS_AS(sph::CellList<D>(box, 0.5 * box.length(0) + 0.01), std::invalid_argument);
  CHECK_NOTHROW(sph::CellList<D>(box, 0.49));  // the shortest axis is 1.0 long
}

TEMPLATE_TEST_CASE_SIG("Verlet lists stay complete until a particle has moved half the skin", "[unit][sph][neighbours]",
                       ((int D), D), 1, 2, 3) {
  const auto box = test_box<D>(true);
  auto x = random_points(box, 400, 23);
  const double reach = 0.1, skin = 0.04;
  sph::NeighbourList<D> list(box, reach + skin);
  CHECK(list.update(x, reach, skin));  // first build
  CHECK_FALSE(list.update(x, reach, skin));
  std::mt19937_64 engine(3);
  std::uniform_real_distribution<double> jiggle(-1.0, 1.0);
  // Every particle moves by less than skin / 2: the old lists still hold every pair within reach.
  for (auto& p : x) {
    Vec<D> d;
    for (int a = 0; a < D; ++a) d[a] = jiggle(engine);
    p += (0.49 * skin / 2) * d.normalized();
  }
  CHECK_FALSE(list.stale(x, reach));
  CHECK(verlet_sets<D>(list, x, reach) == sph::brute_force_neighbours<D>(box, x, reach));
  CHECK(list.builds() == 1);
  // One particle moves more than skin / 2: stale, and update rebuilds.
  x[17][0] += 0.6 * skin;
  CHECK(list.stale(x, reach));
  CHECK(list.update(x, reach, skin));
  CHECK(list.builds() == 2);
  CHECK(verlet_sets<D>(list, x, reach) == sph::brute_force_neighbours<D>(box, x, reach));
}

TEMPLATE_TEST_CASE_SIG("Verlet lists with a radius per particle hold exactly each particle's own neighbours",
                       "[unit][sph][neighbours]", ((int D), D), 1, 2, 3) {
  // Variable h: most particles search r0, a few (every 17th) 1.7, 2.6 or 4 r0, so that they reach past the 2
  // half-size cells of the median radius; in the periodic box with r0 = 0.12 the widest (0.48 and its skin,
  // capped at half the axis 1.0 long) needs more cells on each side than the axis has: cells sized by it.
  for (bool periodic : {true, false}) {
    const auto box = test_box<D>(periodic);
    auto x = random_points(box, D == 1 ? 300 : 600, 31 + D);
    for (double r0 : {0.05, 0.12}) {
      INFO((periodic ? "periodic" : "open") << " r0 " << r0);
      std::vector<double> reach(x.size(), r0);
      for (std::size_t i = 0; i < x.size(); i += 17)
        reach[i] = (i % 3 == 0 ? 1.7 : i % 3 == 1 ? 2.6 : 4.0) * r0;
      const double skin = 0.2 * r0;
      sph::NeighbourList<D> list(box, r0);
      CHECK(list.update(x, reach, skin));
      auto own_sets = [&](std::span<const Vec<D>> p, bool cut) {  // the list's sets, cut at reach_i or not
        std::vector<std::vector<int>> out(p.size());
        const auto order = list.order();
        for (int k = 0; k < static_cast<int>(p.size()); ++k) {
          const int i = order[k];
          for (int k2 : list.neighbours(k)) {
            const int j = order[k2];
            if (!cut || sph::squared_norm<D>(box.minimum_image(p[i] - p[j])) < reach[i] * reach[i])
              out[i].push_back(j);
          }
          std::sort(out[i].begin(), out[i].end());
        }
        return out;
      };
      double half = 1.0;  // half the shortest periodic axis: no radius above it (unless its reach is)
      for (int a = 0; a < D; ++a) half = std::min(half, periodic ? 0.5 * box.length(a) : 1.0);
      // Brute force within reach_i + extra, capped at half.
      auto oracle = [&](std::span<const Vec<D>> p, double extra) {
        std::vector<std::vector<int>> out(p.size());
        for (std::size_t i = 0; i < p.size(); ++i) {
          const double r = std::min(reach[i] + extra, std::max(reach[i], half));
          for (std::size_t j = 0; j < p.size(); ++j)
            if (j != i && sph::squared_norm<D>(box.minimum_image(box.wrap(p[i]) - box.wrap(p[j]))) < r * r)
              out[i].push_back(static_cast<int>(j));
        }
        return out;
      };
      CHECK(own_sets(x, false) == oracle(x, skin));  // exactly the pairs within reach_i + skin, nothing more
      CHECK(list.radius() == Approx(std::min(4.0 * r0 + skin, half)).epsilon(0).margin(1e-15));
      // Moving every particle by less than skin / 2 keeps them complete; a larger reach makes them stale.
      std::mt19937_64 engine(7);
      std::uniform_real_distribution<double> jiggle(-1.0, 1.0);
      auto moved = x;
      for (auto& p : moved) {
        Vec<D> d;
        for (int a = 0; a < D; ++a) d[a] = jiggle(engine);
        p += (0.49 * skin / 2) * d.normalized();
      }
      CHECK_FALSE(list.stale(moved, reach));
      CHECK_FALSE(list.update(moved, reach, skin));
      CHECK(own_sets(moved, true) == oracle(moved, 0.0));
      reach[5] += 0.6 * skin;  // beyond what the moves left of its skin
      CHECK(list.stale(moved, reach));
      CHECK(list.update(moved, reach, skin));
      CHECK(own_sets(moved, false) == oracle(moved, skin));
    }
  }
}

TEST_CASE("A radius per particle near half the period along x: cells sized by the widest",
          "[unit][sph][neighbours]") {
  // 25 cells of r0 / 2 on a periodic axis 1.25 long; a reach of 0.62 needs 13 on each side, 27 > 25: a row of
  // cells searched from both ends at once would run past its last cell. The constructor sizes the cells by
  // it.
  core::Box<1> box;
  box.lo[0] = 0.0;
  box.hi[0] = 1.25;
  box.boundary[0] = {core::Boundary::kPeriodic, core::Boundary::kPeriodic};
  auto x = random_points(box, 200, 41);
  x[0][0] = 0.62;  // in cell 12, the one whose 13 cells each side wrap past both ends
  std::vector<double> reach(x.size(), 0.1);
  reach[0] = 0.62;
  sph::NeighbourList<1> list(box, 0.1);
  list.update(x, reach, 0.0);
  const auto order = list.order();
  std::vector<std::vector<int>> got(x.size()), oracle(x.size());
  for (int k = 0; k < static_cast<int>(x.size()); ++k) {
    for (int k2 : list.neighbours(k)) got[order[k]].push_back(order[k2]);
    std::sort(got[order[k]].begin(), got[order[k]].end());
  }
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = 0; j < x.size(); ++j)
      if (j != i && sph::squared_norm<1>(box.minimum_image(x[i] - x[j])) < reach[i] * reach[i])
        oracle[i].push_back(static_cast<int>(j));
  CHECK(got == oracle);
}

TEMPLATE_TEST_CASE_SIG("A vanishing radius or far-off particles keep the cell counts inside an int",
                       "[unit][sph][neighbours]", ((int D), D), 1, 2, 3) {
  // L / radius = 1e300 cells per periodic axis, and particles 1e300 apart on open axes, used to be converted
  // to int unchecked (undefined behaviour; UBSan's float-cast-overflow). The cells are capped instead, which
  // only makes them larger than the radius: the sets stay exact.
  for (bool periodic : {true, false}) {
    INFO((periodic ? "periodic" : "open"));
    const auto box = test_box<D>(periodic);
    auto x = random_points(box, 50, 9);
    if (!periodic) x[3][0] = 1e300;  // a particle far away on an open axis
    for (double radius : {1e-300, 0.2}) {
      INFO("radius " << radius);
      sph::CellList<D> cells(box, radius);
      cells.build(x);
      CHECK(cells.cell_count() >= 1);
      CHECK(sph::cell_list_neighbours(cells) == sph::brute_force_neighbours<D>(box, x, radius));
    }
  }
}

TEST_CASE("The cell lists' counting sort is stable and the same on 1 and 2 threads", "[unit][sph][neighbours]") {
  // 50,000 items (above the threading threshold) in 3,000 cells, some empty, the keys in random order.
  std::mt19937 random(11);
  std::uniform_int_distribution<int> cell(0, 2999);
  std::vector<int> key(50000);
  for (int& k : key) k = cell(random) / 2 * 2;  // the odd cells stay empty
  const int before = omp_get_max_threads();
  std::vector<int> start1, order1, start2, order2;
  omp_set_num_threads(1);
  sph::counting_sort(key, 3000, start1, order1);
  omp_set_num_threads(2);
  sph::counting_sort(key, 3000, start2, order2);
  omp_set_num_threads(before);
  CHECK(start1 == start2);
  CHECK(order1 == order2);
  REQUIRE(start1.size() == 3001);
  CHECK(start1.front() == 0);
  CHECK(start1.back() == 50000);
  // Every cell's items are its keys, in increasing index order.
  bool grouped = true, increasing = true;
  for (int c = 0; c < 3000; ++c)
    for (int k = start1[c]; k < start1[c + 1]; ++k) {
      grouped = grouped && key[order1[k]] == c;
      increasing = increasing && (k == start1[c] || order1[k - 1] < order1[k]);
    }
  CHECK(grouped);
  CHECK(increasing);
}
