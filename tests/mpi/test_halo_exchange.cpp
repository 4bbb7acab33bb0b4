// Halo exchange (fv/halo_exchange.hpp) on the ranks this executable was started on (mpirun -np N): a field
// whose value names its global cell, f(i) = 1 + i_x + 1000 i_y + 10^6 i_z (exact in double), is exchanged,
// and every ghost of every exchanged side must hold f of the global cell it stands for (wrapped on periodic
// axes); sides on the box's open boundary and on a periodic axis held by one rank are GhostFill's and stay
// untouched. Each axis is split alone and all are split together, on periodic, open and mixed boxes. Sparse
// mode: the row flags of received ghost rows say whether they hold a nonzero value.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "core/decomposition.hpp"
#include "core/mpi_communicator.hpp"
#include "fv/halo_exchange.hpp"
#include "tests/catch_session.hpp"

namespace {

using masslab::core::Boundary;
using masslab::core::Box;
using masslab::core::Communicator;
using masslab::core::Grid;
using masslab::core::Index;
using masslab::core::Vec;
using masslab::fv::kGhostLayers;

std::shared_ptr<const Communicator> world;

double label(const Index<3>& g) {
  return 1.0 + g[0] + 1000.0 * g[1] + 1e6 * g[2];
}

// One decomposition: returns the number of ghosts checked on this rank.
long check_exchange(const Index<3>& cells, const std::array<bool, 3>& periodic, const std::vector<int>& dims,
                    bool zero_field) {
  Box<3> box;
  box.lo = Vec<3>::Zero();
  box.hi = Vec<3>(1.0, 2.0, 3.0);
  for (int a = 0; a < 3; ++a)
    box.boundary[a] = periodic[a] ? std::array{Boundary::kPeriodic, Boundary::kPeriodic}
                                  : std::array{Boundary::kOutflow, Boundary::kOutflow};
  const Grid<3> global(box.lo, box.hi, cells);
  const auto d = masslab::core::decompose<3>(*world, global, box, kGhostLayers, dims);
  const Grid<3> g = d.block.with_ghost(kGhostLayers);
  const masslab::fv::RowLayout<3> rows(g);
  masslab::fv::HaloExchange<3> halo(d, g, rows);
  const double untouched = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> q(g.padded_size(), untouched);
  g.for_each_cell([&](const Index<3>& i) {
    Index<3> gi;
    for (int a = 0; a < 3; ++a) gi[a] = g.first()[a] + i[a];
    q[g.offset(i)] = zero_field ? 0.0 : label(gi);
  });
  std::vector<unsigned char> flags(rows.flag_count(), 7);  // 7: not set by the exchange
  halo.exchange(q.data(), flags.data());
  long checked = 0;
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      const bool exchanged = d.exchanged(a, side);
      // The ghosts of this side: layers k = 1..G outside the block, over the interior of the other axes.
      Index<3> lo{}, hi = g.cells();
      lo[a] = side == 0 ? -kGhostLayers : g.cells(a);
      hi[a] = lo[a] + kGhostLayers;
      for (int z = lo[2]; z < hi[2]; ++z)
        for (int y = lo[1]; y < hi[1]; ++y)
          for (int x = lo[0]; x < hi[0]; ++x) {
            const Index<3> i{x, y, z};
            const double v = q[g.offset(i)];
            if (!exchanged) {
              REQUIRE(std::isnan(v));
              continue;
            }
            Index<3> gi;
            for (int b = 0; b < 3; ++b) gi[b] = g.first()[b] + i[b];
            gi[a] = (gi[a] + cells[a]) % cells[a];  // across a periodic side: the other end
            INFO("rank " << world->rank() << " axis " << a << " side " << side << " ghost " << x << "," << y
                         << "," << z);
            REQUIRE(v == (zero_field ? 0.0 : label(gi)));
            ++checked;
          }
      if (!exchanged || a == 0) continue;
      // y and z ghost rows: flagged by what they received.
      for (int k = lo[a]; k < hi[a]; ++k) {
        Index<3> i{};
        i[a] = k;
        REQUIRE(flags[rows.row_index(i)] == (zero_field ? 0 : 1));
      }
    }
  return checked;
}

}  // namespace

TEST_CASE("Every exchanged ghost holds the value of the neighbour's cell it stands for", "[mpi][halo]") {
  const int p = world->size();
  const Index<3> cells{4 * p + 1, 3 * p + 2, 3 * p};  // uneven blocks on every axis
  const std::vector<std::vector<int>> splits{{p, 1, 1}, {1, p, 1}, {1, 1, p}, {}};
  const std::vector<std::array<bool, 3>> boxes{
      {true, true, true}, {false, false, false}, {true, false, true}};
  long total = 0;
  for (const auto& dims : splits)
    for (const auto& periodic : boxes)
      for (bool zero : {false, true}) {
        CAPTURE(dims, periodic[0], periodic[1], periodic[2], zero);
        const long n = check_exchange(cells, periodic, dims, zero);
        total += world->sum(n);
      }
  // Every split axis has two exchanged sides per block where periodic: something was checked on every layout.
  CHECK(total > 0);
}

int main(int argc, char* argv[]) {
  world = masslab::core::mpi_world_communicator(&argc, &argv);
  const int result = masslab::testing::run_catch_session(argc, argv);
  world.reset();
  return result;
}
