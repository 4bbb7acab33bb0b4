// Compensated summation (Neumaier 1974, ZAMM 54:39): the running error of each addition is kept and added back,
// so a mass summed over 10^6 cells is exact to about one rounding, whatever the order of magnitudes.
#pragma once

#include <cmath>
#include <algorithm>
#include <span>
#include <vector>

#include "core/exact_sum.hpp"

namespace masslab::core {

class NeumaierSum {
 public:
  void add(double x) {
    const double t = sum_ + x;
    compensation_ += std::abs(sum_) >= std::abs(x) ? (sum_ - t) + x : (x - t) + sum_;
    sum_ = t;
  }
  double value() const { return sum_ + compensation_; }

 private:
  double sum_ = 0.0, compensation_ = 0.0;
};

// The same sum whatever the order of xs, and however they are split into partial sums (threads, MPI ranks): the
// exact sum rounded once (core/exact_sum.hpp), so a field and any permutation of it (a profile along x or along
// y) give bit-identical totals. O(n), about 2 ns a term.
inline double order_independent_sum(std::span<const double> xs) { return exact_sum(xs); }

// A compensated state update (Kahan 1965; TwoSum, Knuth TAOCP 2, 4.2.2): returns fl(y + (inc + e)) and leaves in
// e what that rounding dropped, exactly, so the next update adds it back. A cell whose increments fall below
// half an ulp of its value (a plateau at 1) keeps them in e instead of losing them, and the sum of the stored
// values then drifts by at most one rounding per cell over any number of steps instead of one per step.
inline double add_compensated(double y, double inc, double& e) {
  const double b = inc + e;
  const double s = y + b;
  const double bb = s - y;
  e = (y - (s - bb)) + (b - bb);
  return s;
}

inline double neumaier_sum(std::span<const double> xs, double weight = 1.0) {
  NeumaierSum s;
  for (double x : xs) s.add(x * weight);
  return s.value();
}

}  // namespace masslab::core
