# Stress tests (bad input through the real command line, blow-ups), label "stress".
masslab_test_executable(masslab_stress_tests stress
  test_bad_input.cpp
)
add_dependencies(masslab_stress_tests masslab)
