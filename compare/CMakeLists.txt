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
# libmasslab_openmp_policy.so (defined in the top-level CMakeLists.txt, openmp_policy_constructor.cpp) sets the
# OpenMP wait policy in a constructor that must run before libgomp's. The loader starts the libraries a
# program needs in reverse order of its list, each after its own dependencies, so it must come after libgomp
# and after every library that needs libgomp (Debian's muparser does): last. CMake orders a target's own
# libraries before those they bring, so it is named here, where this directory's executables end their link
# line; it stays in the list although no symbol of it is linked (masslab looks its one function up at run
# time). A stress test checks that masslab starts once.
string(APPEND CMAKE_CXX_STANDARD_LIBRARIES
       " -Wl,--push-state,--no-as-needed ${PROJECT_BINARY_DIR}/libmasslab_openmp_policy.so -Wl,--pop-state")
add_dependencies(masslab masslab_openmp_policy)
target_compile_definitions(masslab PRIVATE MASSLAB_CASES_DIR="${MASSLAB_CASES_DIR}")
# Found next to the program in the build tree, in ../lib once installed.
set_target_properties(masslab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}
                                         INSTALL_RPATH "$ORIGIN;$ORIGIN/../lib")

install(TARGETS masslab_compare EXPORT masslabTargets ARCHIVE DESTINATION lib LIBRARY DESTINATION lib)
install(TARGETS masslab RUNTIME DESTINATION bin)
install(DIRECTORY ./ DESTINATION include/masslab/compare FILES_MATCHING PATTERN "*.hpp")
