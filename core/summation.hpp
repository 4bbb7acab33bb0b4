// Compensated summation (Neumaier 1974, ZAMM 54:39): the running error of each addition is kept and added back,
// so a mass summed over 10^6 cells is exact to about one rounding, whatever the order of magnitudes.
#pragma once

#include <cmath>
#include <span>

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

inline double neumaier_sum(std::span<const double> xs, double weight = 1.0) {
  NeumaierSum s;
  for (double x : xs) s.add(x * weight);
  return s.value();
}

}  // namespace masslab::core
