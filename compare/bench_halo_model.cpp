// halo_model: bytes and messages per step of the halo exchange for a rank count, and their time on a link.
#include "compare/bench_halo_model.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

namespace masslab::compare {

HaloModelRow halo_model(const std::array<int, 3>& cells, int ranks, const HaloModelOptions& o) {
  HaloModelRow best;
  best.ranks = ranks;
  double least = std::numeric_limits<double>::infinity();
  for (int dx = ranks; dx >= 1; --dx) {
    if (ranks % dx) continue;
    for (int dy = std::min(dx, ranks / dx); dy >= 1; --dy) {
      if ((ranks / dx) % dy) continue;
      const int dz = ranks / dx / dy;
      if (dz > dy) continue;
      const std::array<int, 3> dims{dz, dy, dx};  // the most ranks on z, as core/mpi_communicator.cpp places them
      HaloModelRow r;
      r.ranks = ranks;
      r.dims = dims;
      bool fits = true;
      for (int a = 0; a < 3; ++a) {
        r.block[a] = (cells[a] + dims[a] - 1) / dims[a];
        fits = fits && (dims[a] == 1 || cells[a] / dims[a] >= o.ghost_layers);
      }
      if (!fits) continue;
      // The busiest rank: an interior block, both faces of every split axis exchanged (and of a periodic
      // one).
      double face_cells = 0, messages = 0, total = 0;
      for (int a = 0; a < 3; ++a) {
        if (dims[a] == 1) continue;
        const double face = static_cast<double>(r.block[(a + 1) % 3]) * r.block[(a + 2) % 3];
        face_cells += 2 * face;
        messages += 2;
        // All ranks: every internal face of the axis is crossed both ways, and the wrap-around where
        // periodic.
        const double planes = o.periodic[a] ? dims[a] : dims[a] - 1;
        total += 2 * planes * static_cast<double>(cells[(a + 1) % 3]) * cells[(a + 2) % 3];
      }
      const double per_stage = 8.0 * o.ghost_layers;
      r.bytes_per_rank = per_stage * o.stages * face_cells;
      r.messages_per_rank = messages * o.stages;
      r.total_bytes = per_stage * o.stages * total;
      const double block_cells = static_cast<double>(r.block[0]) * r.block[1] * r.block[2];
      r.compute_s = block_cells * o.stages / o.rate_per_rank;
      r.comm_s = r.bytes_per_rank / o.bandwidth_B_per_s + r.messages_per_rank * o.latency_s;
      // Least halo; of equal ones the most even split (2x2x2 before 4x2x1, as MPI_Dims_create).
      const bool fewer = r.bytes_per_rank < least * (1 - 1e-12);
      const bool even = r.bytes_per_rank <= least * (1 + 1e-12) && dims[2] < best.dims[2];
      if (fewer || even) least = std::min(least, r.bytes_per_rank), best = r;
    }
  }
  return best;
}

std::string halo_model_text(const std::vector<HaloModelRow>& rows, const HaloModelOptions& o,
                            const std::string& title) {
  std::string s = fmt::format(
      "{}\n  model: {} stages a step, {} ghost layers, a link of {:.3g} GB/s and {:.3g} us a message, {:.3e} "
      "cell-stage updates/s a rank (measured), no overlap\n",
      title, o.stages, o.ghost_layers, o.bandwidth_B_per_s * 1e-9, o.latency_s * 1e6, o.rate_per_rank);
  s += "  | ranks | dims | block | MB/step a rank | messages/step a rank | MB/step all | compute ms/step | "
       "halo ms/step | efficiency |\n";
  for (const auto& r : rows)
    s += fmt::format("  | {} | {}x{}x{} | {}x{}x{} | {:.3f} | {:g} | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n",
                     r.ranks, r.dims[0], r.dims[1], r.dims[2], r.block[0], r.block[1], r.block[2],
                     r.bytes_per_rank * 1e-6, r.messages_per_rank, r.total_bytes * 1e-6, r.compute_s * 1e3,
                     r.comm_s * 1e3, r.compute_s / (r.compute_s + r.comm_s));
  return s;
}

}  // namespace masslab::compare
