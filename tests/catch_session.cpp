// Catch2's implementation (its session, reporters and matchers), compiled once and linked into every test
// executable: it took 21 to 26 s of compiler time in each of five.
#define CATCH_CONFIG_RUNNER
#include "tests/catch_session.hpp"

#include <catch2/catch.hpp>

namespace masslab::testing {

int run_catch_session(int argc, char* argv[]) {
  return Catch::Session().run(argc, argv);
}

}  // namespace masslab::testing
