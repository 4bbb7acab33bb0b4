// The first exception thrown by the iterations of an OpenMP loop, kept and rethrown after the loop: an
// exception must not leave a parallel region (OpenMP 5.2, section 1.2.4: a throw inside a structured block
// must be caught in the same thread and region).
//   core::FirstException error;
//   #pragma omp parallel for
//   for (long i = 0; i < n; ++i) error.capture([&] { out[i] = f(i); });
//   error.rethrow();
#pragma once

#include <exception>

namespace masslab::core {

class FirstException {
 public:
  // Runs body(); an exception it throws is kept if it is the first, and the iteration ends.
  template <class Body>
  void capture(Body&& body) noexcept {
    try {
      body();
    } catch (...) {
      keep(std::current_exception());
    }
  }
  // Rethrows the kept exception, if any (after the loop, outside the parallel region).
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void keep(std::exception_ptr e) noexcept {
#pragma omp critical(masslab_first_exception)
    if (!error_) error_ = std::move(e);
  }
  std::exception_ptr error_;
};

}  // namespace masslab::core
