// compare::halo_model: the bytes and messages of the halo exchange per step, against counts made by hand.
#include <catch2/catch.hpp>

#include "compare/bench_halo_model.hpp"

using masslab::compare::halo_model;
using masslab::compare::HaloModelOptions;

TEST_CASE("The halo model counts 3 layers of every exchanged face for every stage", "[unit][mpi]") {
  HaloModelOptions o;  // SSPRK3, 3 ghost layers, periodic
  const auto one = halo_model({128, 128, 128}, 1, o);
  CHECK(one.bytes_per_rank == 0);
  CHECK(one.messages_per_rank == 0);
  // Two ranks split z: each sends both z faces, 3 layers of 128^2 cells, 3 stages.
  const auto two = halo_model({128, 128, 128}, 2, o);
  CHECK(two.dims == std::array<int, 3>{1, 1, 2});
  CHECK(two.bytes_per_rank == 8.0 * 3 * 3 * 2 * 128 * 128);
  CHECK(two.messages_per_rank == 6);
  CHECK(two.total_bytes == 2 * two.bytes_per_rank);
  // 1024^3 on 512 ranks: 8 x 8 x 8 blocks of 128^3, six faces each.
  const auto big = halo_model({1024, 1024, 1024}, 512, o);
  CHECK(big.dims == std::array<int, 3>{8, 8, 8});
  CHECK(big.block == std::array<int, 3>{128, 128, 128});
  CHECK(big.bytes_per_rank == 8.0 * 3 * 3 * 6 * 128 * 128);
  CHECK(big.messages_per_rank == 18);
  CHECK(big.total_bytes == 512 * big.bytes_per_rank);
  // Open (non-periodic) axes: the wrap-around planes are not crossed.
  o.periodic = {false, false, false};
  CHECK(halo_model({128, 128, 128}, 2, o).total_bytes == 8.0 * 3 * 3 * 2 * 128 * 128);
}
