# Catch2 tests, discovered by CTest and labelled: unit (seconds), verification (orders, reference tables,
# conservation; minutes), stress (bad input, NaN, long runs). The README's test command runs all three.
include(Catch)

# Catch2's implementation, compiled once for every test executable (it took 21 to 26 s of compiler time in each
# of five), and the main of those that need no MPI.
add_library(masslab_catch_session OBJECT catch_session.cpp)
target_include_directories(masslab_catch_session PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(masslab_catch_session PRIVATE Catch2::Catch2 masslab_tuning)
add_library(masslab_test_main OBJECT main.cpp)
target_include_directories(masslab_test_main PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(masslab_test_main PRIVATE GSL::gsl masslab_warnings masslab_tuning)

function(masslab_test_executable target label)
  add_executable(${target} ${ARGN})
  target_link_libraries(${target} PRIVATE masslab_test_main masslab_catch_session masslab_compare Catch2::Catch2
                                          masslab_warnings masslab_tuning)
  target_compile_definitions(${target} PRIVATE MASSLAB_CASES_DIR="${MASSLAB_CASES_DIR}"
                                               MASSLAB_EXECUTABLE="$<TARGET_FILE:masslab>")
  # One OpenMP thread per test: ctest runs tests side by side, and oversubscribed OpenMP spins badly.
  # Tests about threading set their thread count themselves.
  catch_discover_tests(${target} PROPERTIES LABELS ${label} ENVIRONMENT OMP_NUM_THREADS=1)
endfunction()

add_subdirectory(unit)
add_subdirectory(verification)
add_subdirectory(stress)
add_subdirectory(mpi)

# Packaging: cmake --install, then find_package(masslab) from a separate project.
add_test(NAME "Installed masslab is usable through find_package" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/run_install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties("Installed masslab is usable through find_package" PROPERTIES LABELS stress TIMEOUT 300)
