// The Catch2 main of every test executable: GSL's error handler off for the whole run, once, before any thread,
// as masslab's own main does (core/quadrature.hpp: QAG's round-off statuses on jumps are returned, not reported).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <gsl/gsl_errno.h>

int main(int argc, char* argv[]) {
  gsl_set_error_handler_off();
  return Catch::Session().run(argc, argv);
}
