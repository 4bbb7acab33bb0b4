// OpenMP's wait policy for the masslab executable (issue 10, "threads that never lose"): libgomp spins a
// waiting thread for about 3 ms (GOMP_SPINCOUNT 300000) before it sleeps, and with a core taken by another
// process such spinning made 2 threads 10x slower than 1 (DESIGN.md section 10). The default here is
// OMP_WAIT_POLICY=passive (waiting threads sleep at once); a user's OMP_WAIT_POLICY or GOMP_SPINCOUNT always
// wins. Measured with `bench --throughput --loaded` on the 2-vCPU VM: bounded spins (GOMP_SPINCOUNT 1000,
// 10000) still made 2 threads 2 to 4x slower than 1 on fine-grained steps (32^3 donor); passive kept the ratio
// below 1.2, at a cost of some 25 us per parallel region (one region per Runge-Kutta stage) on an idle machine.
// Under valgrind the constructor runs first as well (one start, passive: checked with --tool=none); only where
// masslab falls back to the exec does valgrind, which does not follow it by default, need OMP_WAIT_POLICY set.
#pragma once

#include <string>

namespace masslab::compare {

// The value given to OMP_WAIT_POLICY when the user set neither OMP_WAIT_POLICY nor GOMP_SPINCOUNT.
inline constexpr const char* kDefaultWaitPolicy = "passive";

// Called first thing in main(). libgomp reads its environment in a library constructor, before main() runs,
// so a setenv() there comes too late. The masslab executable is linked with libmasslab_openmp_policy.so, whose
// constructor sets OMP_WAIT_POLICY before libgomp's runs (compare/openmp_policy_constructor.cpp); this checks
// that it did. Where it came too late, or in a program without that library when the user set neither
// variable, this sets the variable and executes the program again (same pid, same arguments: /proc/self/exe),
// and the second start finds it set. Returns normally when nothing is to be done, and when the exec fails
// (the run then keeps libgomp's own default).
void adopt_default_wait_policy(char** argv);

// The wait settings the OpenMP runtime of this process started with, for benchmark lines:
// "OMP_WAIT_POLICY=passive", "GOMP_SPINCOUNT=10000", both, or "libgomp default (spin about 3 ms)".
std::string wait_policy();

}  // namespace masslab::compare
