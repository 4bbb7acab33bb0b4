# masslab_fv: weak-form finite volumes (and the strong-form differences) on Grid<D>.
add_library(masslab_fv
  scheme.cpp
  scheme_ppm.cpp
  face_velocities.cpp
  ghost_fill.cpp
  inflow_rule.cpp
  halo_exchange.cpp
  flux_divergence.cpp
  fused_runge_kutta.cpp
  fv_settings.cpp
  fv_solver.cpp
  stability_limit.cpp
  strong_settings.cpp
  strong_stability.cpp
  strong_solver.cpp
)
add_library(masslab::fv ALIAS masslab_fv)
target_link_libraries(masslab_fv PUBLIC masslab_core fmt::fmt OpenMP::OpenMP_CXX PRIVATE masslab_warnings masslab_tuning)
# The face kernels (every scheme's face_row_fluxes is instantiated in scheme.cpp) assume no trapping floating-point
# exceptions, so GCC 12 may evaluate both sides of a limiter's or an upwind choice's condition and select: without
# it the limited PLM schemes and every face-velocity row kept their branches and stayed scalar (PLM-MC 2.0e8 ->
# 3.3e8 cell-stage/s at 128^3, WENO5-Z with face velocities 2x). PPM, slower so, is compiled in scheme_ppm.cpp
# without it. No rounding changes: exception flags alone (fields bit-identical, compared on 5 cases x 4 schemes).
set_source_files_properties(scheme.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
set_target_properties(masslab_fv PROPERTIES EXPORT_NAME fv)
install(TARGETS masslab_fv EXPORT masslabTargets ARCHIVE DESTINATION lib LIBRARY DESTINATION lib)
install(DIRECTORY ./ DESTINATION include/masslab/fv FILES_MATCHING PATTERN "*.hpp")
