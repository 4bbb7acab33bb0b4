# masslab_compare: metrics, runs, convergence studies, outputs; and the masslab executable.
add_library(masslab_compare
  metrics.cpp
  convergence.cpp
  measure.cpp
  run_checkpoint.cpp
  solver_registry.cpp
  output.cpp
  gnuplot.cpp
  bench.cpp
  bench_busy_loop.cpp
  bench_loaded.cpp
  bench_scaling.cpp
  bench_triad.cpp
  bench_halo_model.cpp
  openmp_start.cpp
  work_precision.cpp
  vtk_writer.cpp
  kernels_report.cpp
  sph_bench.cpp
  stability.cpp
  stability_report.cpp
)
add_library(masslab::compare ALIAS masslab_compare)
target_link_libraries(masslab_compare PUBLIC masslab_fv masslab_sph masslab_core fmt::fmt GSL::gsl PRIVATE masslab_warnings masslab_tuning)
set_target_properties(masslab_compare PROPERTIES EXPORT_NAME compare)

add_executable(masslab main.cpp)
target_link_libraries(masslab PRIVATE masslab_compare CLI11::CLI11 masslab_warnings masslab_tuning)
target_compile_definitions(masslab PRIVATE MASSLAB_CASES_DIR="${MASSLAB_CASES_DIR}")
set_target_properties(masslab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

install(TARGETS masslab_compare EXPORT masslabTargets ARCHIVE DESTINATION lib LIBRARY DESTINATION lib)
install(TARGETS masslab RUNTIME DESTINATION bin)
install(DIRECTORY ./ DESTINATION include/masslab/compare FILES_MATCHING PATTERN "*.hpp")
