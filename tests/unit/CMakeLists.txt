# Unit tests (seconds each), label "unit".
masslab_test_executable(masslab_unit_tests unit
  test_arkode.cpp
  test_core.cpp
  test_exact_sum.cpp
  test_halo_model.cpp
  test_exact_solution.cpp
  test_traced_exact.cpp
  test_separable_averages.cpp
  test_compact_averages.cpp
  test_case_loader.cpp
  test_reconstruction.cpp
  test_face_velocities.cpp
  test_ghost_fill.cpp
  test_flux_divergence.cpp
  test_fused_runge_kutta.cpp
  test_local_runge_kutta.cpp
  test_periodic_wrap.cpp
  test_segmented_sweep.cpp
  test_stability_limit.cpp
  test_gnuplot.cpp
  test_sph_kernels.cpp
  test_sph_neighbours.cpp
  test_sph_density.cpp
  test_sph_solver.cpp
  test_strong_form.cpp
  test_measure_reference.cpp
)
