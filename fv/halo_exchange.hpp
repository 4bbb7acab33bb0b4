// The halo exchange of a distributed finite-volume block (core/decomposition.hpp): before each sweep, the
// kGhostLayers cells nearest each face shared with another rank go to that rank, and its cells fill this
// block's ghosts there - the values GhostFill would copy in one process, so a distributed run computes every
// face flux from the same numbers. Only the faces of the block are exchanged, not its edges and corners: the
// sweep reads ghosts along one axis at a time (dimension by dimension). Sparse mode: a received ghost row
// that is not all zero is flagged nonzero (fv/row_layout.hpp). All messages of one exchange are posted at
// once (non-blocking receives and sends, then one wait).
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <vector>

#include "core/decomposition.hpp"
#include "core/grid.hpp"
#include "fv/row_layout.hpp"

namespace masslab::fv {

template <int D>
class HaloExchange {
 public:
  // `ghosted`: the block's storage (Decomposition::block with kGhostLayers); `rows` its row layout. The
  // references must outlive the exchange.
  HaloExchange(const core::Decomposition<D>& decomposition, const core::Grid<D>& ghosted,
               const RowLayout<D>& rows);

  // Ghosts of every exchanged side of q, and their row flags when row_nonzero is given.
  void exchange(double* q, unsigned char* row_nonzero) {
    begin(q);
    finish(q, row_nonzero);
  }
  // The same in two halves, for overlap: begin() sends the layers of q and posts the receives; finish() waits and
  // writes the ghosts (and flags). Between the two the caller may read q's interior, and write nothing of it.
  void begin(const double* q);
  void finish(double* q, unsigned char* row_nonzero);
  // What one exchange sends from this rank: messages and bytes.
  int messages() const { return static_cast<int>(sides_.size()); }
  std::size_t bytes() const;

 private:
  struct Side {
    int axis = 0, side = 0, peer = core::Communicator::kNoRank;
    std::vector<std::ptrdiff_t> send_at, receive_at;  // storage offsets, in message order
    std::vector<std::size_t> receive_flags;           // per group of `group` received values: its row's flag
    std::size_t group = 1;
    std::vector<double> send, receive;
  };
  const core::Decomposition<D>& d_;
  const RowLayout<D>& rows_;
  std::vector<Side> sides_;
  std::vector<core::Communicator::Transfer> transfers_;
  std::unique_ptr<core::Communicator::PendingExchange> pending_;
};

extern template class HaloExchange<1>;
extern template class HaloExchange<2>;
extern template class HaloExchange<3>;

}  // namespace masslab::fv
