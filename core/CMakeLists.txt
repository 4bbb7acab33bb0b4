# masslab_core: the shared mesh-and-field interface, case files, exact solutions, quadrature, time integration.
add_library(masslab_core
  box.cpp
  grid.cpp
  params.cpp
  expression.cpp
  profile.cpp
  velocity.cpp
  characteristics.cpp
  exact_solution.cpp
  quadrature.cpp
  separable.cpp
  remap.cpp
  butcher_tableau.cpp
  time_integrator.cpp
  arkode_integrator.cpp
  make_time_integrator.cpp
  settings_reader.cpp
  case_loader.cpp
  checkpoint.cpp
  communicator.cpp
  decomposition.cpp
)
add_library(masslab::core ALIAS masslab_core)
target_include_directories(masslab_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/masslab>)
target_link_libraries(masslab_core
  PUBLIC Eigen3::Eigen SUNDIALS::arkode SUNDIALS::cvode SUNDIALS::nvecserial GSL::gsl tomlplusplus::tomlplusplus fmt::fmt OpenMP::OpenMP_CXX
  PRIVATE muparser::muparser masslab_warnings)
if(MASSLAB_HAVE_MPI)
  target_sources(masslab_core PRIVATE mpi_communicator.cpp)
  # The C API only: without the skip macros Open MPI's and MPICH's mpi.h pull in the deprecated C++ bindings,
  # and with them a library (libmpi_cxx) every start of every program would load for nothing.
  target_compile_definitions(masslab_core PRIVATE MASSLAB_HAVE_MPI OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
  target_link_libraries(masslab_core PRIVATE MPI::MPI_C SUNDIALS::nvecmpiplusx)
endif()
# The tuning flags (-march=native) are PUBLIC: Eigen's alignment, and so the layout of our types, depends on them,
# so everything linking masslab must be compiled the same way.
target_link_libraries(masslab_core PUBLIC masslab_tuning)
set_target_properties(masslab_core PROPERTIES EXPORT_NAME core)
install(TARGETS masslab_core EXPORT masslabTargets ARCHIVE DESTINATION lib LIBRARY DESTINATION lib)
install(DIRECTORY ./ DESTINATION include/masslab/core FILES_MATCHING PATTERN "*.hpp")
