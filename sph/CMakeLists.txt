# masslab_sph: SPH particles, kernels, neighbour search, densities and the particle solver.
add_library(masslab_sph cell_sort.cpp kernel_box_fraction.cpp neighbours.cpp particles.cpp periodic_wrap.cpp density.cpp projection.cpp kernel_properties.cpp sph_settings.cpp sph_solver.cpp)
add_library(masslab::sph ALIAS masslab_sph)
target_link_libraries(masslab_sph PUBLIC masslab_core fmt::fmt OpenMP::OpenMP_CXX PRIVATE masslab_warnings masslab_tuning)
# sqrt without errno, and no trapping floating-point exceptions assumed, so the pair loops vectorise: without
# -fno-trapping-math GCC 12 keeps the kernels' (q < 1 ? ... : 0) parts as branches (it may not speculate a
# multiplication) and the cubic pair loop stayed scalar. Neither changes a rounding: exception flags alone.
target_compile_options(masslab_sph PRIVATE -fno-math-errno -fno-trapping-math)
set_target_properties(masslab_sph PROPERTIES EXPORT_NAME sph)
install(TARGETS masslab_sph EXPORT masslabTargets ARCHIVE DESTINATION lib LIBRARY DESTINATION lib)
install(DIRECTORY ./ DESTINATION include/masslab/sph FILES_MATCHING PATTERN "*.hpp")
