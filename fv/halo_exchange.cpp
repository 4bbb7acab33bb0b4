// HaloExchange: offsets of the layers sent and received, packed and unpacked around one
// Communicator::exchange.
#include "fv/halo_exchange.hpp"

#include <algorithm>

namespace masslab::fv {

using core::Index;

template <int D>
HaloExchange<D>::HaloExchange(const core::Decomposition<D>& d, const core::Grid<D>& g,
                              const RowLayout<D>& rows)
    : d_(d), rows_(rows) {
  if constexpr (D == 1) return;  // 1D runs on one rank (FvSolver); GCC 12 also misreads the loop below there
  for (int a = 0; a < D; ++a)
    for (int side = 0; side < 2; ++side) {
      if (!d.exchanged(a, side)) continue;
      Side s;
      s.axis = a;
      s.side = side;
      s.peer = d.neighbour[a][side];
      s.group = a == 0 ? kGhostLayers : static_cast<std::size_t>(g.cells(0));
      const int n = g.cells(a);
      // Layer k (0 = next to the face): interior cell k (lo) or n - 1 - k (hi) is sent; ghost -1 - k (lo) or
      // n + k (hi) receives the neighbour's layer k. x-rows: the layers of a row are one group.
      Index<D> lo{}, hi = g.cells();
      lo[a] = 0;
      hi[a] = 1;
      Index<D> i = lo;
      auto visit = [&](auto&& f) {  // transverse interior cells, x fastest, then the layers
        std::vector<Index<D>> cells;
        long count = 1;
        for (int b = 0; b < D; ++b) count *= hi[b] - lo[b];
        for (long m = 0; m < count; ++m) {
          Index<D> c{};
          long rest = m;
          for (int b = 0; b < D; ++b) {
            c[b] = lo[b] + static_cast<int>(rest % (hi[b] - lo[b]));
            rest /= hi[b] - lo[b];
          }
          cells.push_back(c);
        }
        if (a == 0) {
          for (const auto& t : cells)
            for (int k = 0; k < kGhostLayers; ++k) f(t, k);
        } else {
          for (int k = 0; k < kGhostLayers; ++k)
            for (const auto& t : cells) f(t, k);
        }
      };
      visit([&](const Index<D>& t, int k) {
        i = t;
        i[a] = side == 0 ? k : n - 1 - k;
        s.send_at.push_back(g.offset(i));
        i[a] = side == 0 ? -1 - k : n + k;
        s.receive_at.push_back(g.offset(i));
        if (s.receive_at.size() % s.group == 1 || s.group == 1) s.receive_flags.push_back(rows.row_index(i));
      });
      s.send.resize(s.send_at.size());
      s.receive.resize(s.receive_at.size());
      sides_.push_back(std::move(s));
    }
}

template <int D>
std::size_t HaloExchange<D>::bytes() const {
  std::size_t b = 0;
  for (const auto& s : sides_) b += s.send.size() * sizeof(double);
  return b;
}

template <int D>
void HaloExchange<D>::begin(const double* q) {
  if (sides_.empty()) return;
  transfers_.clear();
  for (auto& s : sides_) {
    for (std::size_t m = 0; m < s.send_at.size(); ++m) s.send[m] = q[s.send_at[m]];
    // Data sent toward lower coordinates carry tag 2a, toward higher 2a + 1; this side receives what its
    // neighbour sent toward it.
    const int send_tag = 2 * s.axis + s.side, receive_tag = 2 * s.axis + (1 - s.side);
    transfers_.push_back({s.peer, send_tag, s.send, {}});
    transfers_.push_back({s.peer, receive_tag, {}, s.receive});
  }
  pending_ = d_.comm->start_exchange(transfers_);
}

template <int D>
void HaloExchange<D>::finish(double* q, unsigned char* row_nonzero) {
  if (!pending_) return;
  pending_->wait();
  pending_.reset();
  for (auto& s : sides_) {
    for (std::size_t m = 0; m < s.receive_at.size(); ++m) q[s.receive_at[m]] = s.receive[m];
    if (!row_nonzero) continue;
    for (std::size_t g = 0; g < s.receive_flags.size(); ++g) {
      const auto first = s.receive.begin() + static_cast<std::ptrdiff_t>(g * s.group);
      const bool nonzero =
          std::any_of(first, first + static_cast<std::ptrdiff_t>(s.group), [](double v) { return v != 0.0; });
      unsigned char& flag = row_nonzero[s.receive_flags[g]];
      flag = s.axis == 0 ? static_cast<unsigned char>(flag || nonzero) : static_cast<unsigned char>(nonzero);
    }
  }
}

template class HaloExchange<1>;
template class HaloExchange<2>;
template class HaloExchange<3>;

}  // namespace masslab::fv
