// The communication of a distributed finite-volume run (fv/halo_exchange.hpp) as a model: per time step each
// rank sends, for every stage, the kGhostLayers cell layers of each of its block faces that borders another
// rank (one message per face), so with block cells b_x, b_y, b_z the bytes per rank and step are
//   8 * stages * G * sum over exchanged faces of the face's cells,
// and the messages 6 * stages on an interior block of a 3D split. With a link bandwidth B and a latency l per
// message, a step costs at least bytes / B + messages * l beside its compute time (no overlap assumed). The
// decomposition is the one of least halo surface with dims in non-increasing order, as MPI_Dims_create
// chooses for a cubic grid. `masslab bench --throughput` prints this table for the case's grid and for 1024^3
// on 512 ranks (README, "Distributed runs").
#pragma once

#include <array>
#include <string>
#include <vector>

namespace masslab::compare {

struct HaloModelRow {
  int ranks = 1;
  std::array<int, 3> dims{1, 1, 1};
  std::array<int, 3> block{};    // cells of the largest block
  double bytes_per_rank = 0;     // per step, the busiest rank
  double messages_per_rank = 0;  // per step, the busiest rank
  double total_bytes = 0;        // per step, all ranks
  double compute_s = 0,
         comm_s = 0;  // per step, the busiest rank: cells x stages / rate, and the model's link time
};

struct HaloModelOptions {
  int stages = 3;        // SSPRK3
  int ghost_layers = 3;  // fv::kGhostLayers
  std::array<bool, 3> periodic{true, true, true};
  double rate_per_rank = 1e8;         // cell-stage updates per second of one rank (measured)
  double bandwidth_B_per_s = 12.5e9;  // 100 Gb/s
  double latency_s = 1.5e-6;
};

HaloModelRow halo_model(const std::array<int, 3>& cells, int ranks, const HaloModelOptions& o);

// A Markdown table of the rows, with the model's assumptions.
std::string halo_model_text(const std::vector<HaloModelRow>& rows, const HaloModelOptions& o,
                            const std::string& title);

}  // namespace masslab::compare
