// Cell data on a Grid<D>: CellField owns ghost-padded storage, FieldView is a non-owning ghost-aware view.
// Interior values can be packed to / unpacked from a contiguous vector (the time integrator's state).
#pragma once

#include <span>
#include <vector>

#include "core/grid.hpp"

namespace masslab::core {

template <int D>
class FieldView {
 public:
  FieldView(const Grid<D>& grid, double* data) : grid_(&grid), data_(data) {}
  double& operator()(const Index<D>& i) const { return data_[grid_->offset(i)]; }
  double* data() const { return data_; }
  const Grid<D>& grid() const { return *grid_; }

 private:
  const Grid<D>* grid_;
  double* data_;
};

template <int D>
class CellField {
 public:
  explicit CellField(const Grid<D>& grid, double value = 0.0) : grid_(grid), data_(grid.padded_size(), value) {}
  const Grid<D>& grid() const { return grid_; }
  double& operator()(const Index<D>& i) { return data_[grid_.offset(i)]; }
  double operator()(const Index<D>& i) const { return data_[grid_.offset(i)]; }
  double* data() { return data_.data(); }
  const double* data() const { return data_.data(); }
  FieldView<D> view() { return FieldView<D>(grid_, data_.data()); }

  // Interior cells in x-fastest order, without ghosts.
  std::vector<double> interior() const {
    std::vector<double> out;
    out.reserve(grid_.interior_size());
    grid_.for_each_cell([&](const Index<D>& i) { out.push_back((*this)(i)); });
    return out;
  }
  void set_interior(std::span<const double> values) {
    std::size_t k = 0;
    grid_.for_each_cell([&](const Index<D>& i) { (*this)(i) = values[k++]; });
  }

 private:
  Grid<D> grid_;
  std::vector<double> data_;
};

}  // namespace masslab::core
