# masslab_fv: weak-form finite volumes (and the strong-form differences) on Grid<D>.
add_library(masslab_fv
  scheme.cpp
  face_velocities.cpp
  ghost_fill.cpp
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
set_target_properties(masslab_fv PROPERTIES EXPORT_NAME fv)
install(TARGETS masslab_fv EXPORT masslabTargets ARCHIVE DESTINATION lib LIBRARY DESTINATION lib)
install(DIRECTORY ./ DESTINATION include/masslab/fv FILES_MATCHING PATTERN "*.hpp")
