// The main of every test executable but the MPI halo tests': GSL's error handler off for the whole run, once,
// before any thread, as masslab's own main does (core/quadrature.hpp: QAG's round-off statuses on jumps are
// returned, not reported); then Catch2's session (tests/catch_session.hpp).
#include <gsl/gsl_errno.h>

#include "tests/catch_session.hpp"

int main(int argc, char* argv[]) {
  gsl_set_error_handler_off();
  return masslab::testing::run_catch_session(argc, argv);
}
