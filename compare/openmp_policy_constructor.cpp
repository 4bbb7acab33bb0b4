// libmasslab_openmp_policy.so: OpenMP's default wait policy set before libgomp reads its environment, so that
// masslab need not execute itself again (compare/openmp_start.hpp; one process start, 5 to 7 ms with the 22
// libraries it loads). libgomp reads OMP_WAIT_POLICY and GOMP_SPINCOUNT in its library constructor, before
// main(). The dynamic loader runs the constructors of the libraries a program needs in reverse order of its
// list, dependencies first: listed after libgomp.so.1 (compare/CMakeLists.txt) and needing only libc, this
// library's constructor runs before libgomp's. A constructor of the program itself, or a .preinit_array entry,
// does not do: the first runs after every library's, and glibc resets `environ` after the second.
// Whether it did run first is checked, not assumed: libgomp's thread count is 1 until its constructor has
// read the environment, the number of CPUs (or OMP_NUM_THREADS) after. Where it ran later, masslab falls
// back to executing itself again with the variable set.
// C linkage and no C++ runtime: only getenv, setenv and dlsym from libc.
#include <dlfcn.h>

#include <cstdlib>

#include "compare/openmp_start.hpp"  // kDefaultWaitPolicy

namespace {

// 0: the user set OMP_WAIT_POLICY or GOMP_SPINCOUNT (nothing done); 1: OMP_WAIT_POLICY set before libgomp
// started; 2: set, but libgomp had already read its environment; 3: setenv failed.
int state = 0;

__attribute__((constructor)) void set_default_wait_policy() {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;  // the user's choice wins
  if (::setenv("OMP_WAIT_POLICY", masslab::compare::kDefaultWaitPolicy, 0) != 0) {
    state = 3;
    return;
  }
  // Looked up, not linked: a dependency on libgomp would have the loader start libgomp first.
  using MaxThreads = int (*)();
  const auto max_threads = reinterpret_cast<MaxThreads>(::dlsym(RTLD_DEFAULT, "omp_get_max_threads"));
  // Before libgomp's constructor its thread count is the static initial value 1; after it, the machine's
  // CPUs or OMP_NUM_THREADS. A count of 1 afterwards (one CPU, no OMP_NUM_THREADS) leaves no thread to wait.
  state = max_threads && max_threads() == 1 ? 1 : 2;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) int masslab_openmp_policy_state() { return state; }
