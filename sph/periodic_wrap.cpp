// core::Box::wrap_coordinate, chunk by chunk: see periodic_wrap.hpp.
#include "sph/periodic_wrap.hpp"

#include <algorithm>
#include <cmath>

namespace masslab::sph {

template <int D>
PeriodicWrap<D>::PeriodicWrap(const core::Box<D>& box) {
  for (std::size_t j = 0; j < kParticles * D; ++j) {
    const int a = static_cast<int>(j % D);
    pattern_[0][j] = box.lo[a];
    pattern_[1][j] = box.length(a);
    pattern_[2][j] = box.hi[a];
    pattern_[3][j] = box.periodic(a) ? 1.0 : 0.0;
  }
}

template <int D>
void PeriodicWrap<D>::operator()(std::span<double> positions) const {
  // Both branches of wrap_coordinate are formed for every coordinate (lo + d for one inside its box, d = x -
  // lo; lo + d - l floor(d / l) for one outside), then the one it takes is selected, a sum that rounded up to
  // hi is brought down by l and one below lo up to lo: no branch and no masked load, so the loop vectorises.
  const auto& [lo, length, hi, periodic] = pattern_;
  constexpr std::size_t kChunk = kParticles * D;
  for (std::size_t k = 0; k < positions.size(); k += kChunk) {
    const std::size_t m = std::min(kChunk, positions.size() - k);
    double* __restrict x = positions.data() + k;
#pragma omp simd
    for (std::size_t j = 0; j < m; ++j) {
      const double v = x[j], l = length[j], d = v - lo[j];
      const double inside = lo[j] + d, outside = lo[j] + d - l * std::floor(d / l);
      const double w = (d >= 0) & (d < l) ? inside : outside, below_hi = w >= hi[j] ? w - l : w;
      x[j] = periodic[j] != 0 ? (below_hi < lo[j] ? lo[j] : below_hi) : v;
    }
  }
}

template class PeriodicWrap<1>;
template class PeriodicWrap<2>;
template class PeriodicWrap<3>;

}  // namespace masslab::sph
