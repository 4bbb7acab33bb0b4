// The shared mesh-and-field interface (DESIGN.md section 3): what every solver exposes to compare/ -
// sample positions (cell centres or particles), the density there, and the volume each sample stands for.
#pragma once

#include <vector>

#include "core/vec.hpp"

namespace masslab::core {

template <int D>
struct Samples {
  std::vector<Vec<D>> positions;
  std::vector<double> values;
  std::vector<double> volumes;
};

}  // namespace masslab::core
