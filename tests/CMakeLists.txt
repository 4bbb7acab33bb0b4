# Catch2 tests, discovered by CTest and labelled: unit (seconds), verification (orders, reference tables,
# conservation; minutes), stress (bad input, NaN, long runs). The README's test command runs all three.
include(Catch)

function(masslab_test_executable target label)
  add_executable(${target} ${PROJECT_SOURCE_DIR}/tests/main.cpp ${ARGN})
  target_link_libraries(${target} PRIVATE masslab_compare Catch2::Catch2 masslab_warnings masslab_tuning)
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
