# Verification tests (orders of accuracy, reference tables, conservation), label "verification".
masslab_test_executable(masslab_verification_tests verification
  test_fv_orders_1d.cpp
  test_conservation.cpp
  test_arkode_fv.cpp
  test_fv_multid.cpp
  test_sph_verification.cpp
  test_strong_orders.cpp
  test_compare.cpp
  test_stability.cpp
)
add_dependencies(masslab_verification_tests masslab)
