// Catch2's session, compiled once (tests/catch_session.cpp) for every test executable: a main calls this
// after its own set-up (GSL's error handler, MPI).
#pragma once

namespace masslab::testing {

// Catch::Session().run(argc, argv): runs the tests the command line selects; the exit status.
int run_catch_session(int argc, char* argv[]);

}  // namespace masslab::testing
