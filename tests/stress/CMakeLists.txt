# Stress tests (bad input through the real command line, blow-ups), label "stress".
masslab_test_executable(masslab_stress_tests stress
  test_bad_input.cpp
  test_bad_cases.cpp
  test_vtk_output.cpp
  test_tables.cpp
  test_restart.cpp
  test_long_run_bounds.cpp
  test_output_layout.cpp
  test_bench_modes.cpp
)
add_dependencies(masslab_stress_tests masslab)
# test_vtk_output.cpp runs read_vtk.py from the source tree; test_bad_cases.cpp reads bad_cases/ there.
target_compile_definitions(masslab_stress_tests PRIVATE MASSLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
