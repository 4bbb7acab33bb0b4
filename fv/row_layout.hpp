// The x-rows of a ghosted grid and the sparse row mask over them: interior row r (numbered over y, then z)
// starts at storage offset offset(r); the mask holds one flag per padded x-row (ghost rows included), 0
// meaning every value of the row is exactly zero, at index row_index(i) of any cell i of the row (DESIGN.md
// section 9).
#pragma once

#include <cstddef>
#include <vector>

#include "core/grid.hpp"

namespace masslab::fv {

// Ghost layers of the weak-form storage: every stencil reads at most three cells beyond a face, so every
// scheme gets three; the scheme's own radius only decides the fewest cells it accepts.
inline constexpr int kGhostLayers = 3;

template <int D>
class RowLayout {
 public:
  explicit RowLayout(const core::Grid<D>& ghosted) : grid_(ghosted) {
    rows_ = static_cast<long>(grid_.interior_size() / static_cast<std::size_t>(grid_.cells(0)));
    for (long r = 0; r < rows_; ++r) {
      offsets_.push_back(grid_.offset(row_start(r)));
      flags_.push_back(row_index(row_start(r)));
    }
    for (int b = 1; b < D; ++b) padded_rows_ *= static_cast<std::size_t>(grid_.padded(b));
  }

  long rows() const { return rows_; }
  std::ptrdiff_t offset(long r) const { return offsets_[r]; }  // first interior cell of row r
  std::size_t flag(long r) const { return flags_[r]; }         // mask index of interior row r
  std::size_t flag_count() const { return padded_rows_; }

  // First cell of interior x-row number r.
  core::Index<D> row_start(long r) const {
    core::Index<D> i{};
    for (int b = 1; b < D; ++b) {
      i[b] = static_cast<int>(r % grid_.cells(b));
      r /= grid_.cells(b);
    }
    return i;
  }
  // Mask index of the x-row through padded cell i (i[0] ignored; ghost cells have negative indices).
  std::size_t row_index(const core::Index<D>& i) const {
    std::size_t r = 0, s = 1;
    for (int b = 1; b < D; ++b) {
      r += static_cast<std::size_t>(i[b] + kGhostLayers) * s;
      s *= static_cast<std::size_t>(grid_.padded(b));
    }
    return r;
  }

 private:
  core::Grid<D> grid_;
  long rows_ = 1;
  std::vector<std::ptrdiff_t> offsets_;
  std::vector<std::size_t> flags_;
  std::size_t padded_rows_ = 1;
};

}  // namespace masslab::fv
