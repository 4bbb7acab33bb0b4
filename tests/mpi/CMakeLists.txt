# MPI tests, label "mpi" (run by the README's test command where MPI is built in; the serial build has none):
# the halo exchange on 2, 3 and 4 ranks, and masslab runs under mpirun that must give the one-process answer bit
# for bit. Ranks are oversubscribed on a small machine and may run as root (CI containers).
if(NOT MASSLAB_HAVE_MPI)
  return()
endif()
set(masslab_mpi_environment
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1;OMP_NUM_THREADS=1")

add_executable(masslab_halo_tests test_halo_exchange.cpp)
target_link_libraries(masslab_halo_tests PRIVATE masslab_catch_session masslab_fv Catch2::Catch2 masslab_warnings masslab_tuning)
foreach(n 2 3 4)
  set(name "Halo exchange on ${n} ranks: every ghost of every exchanged side holds its neighbour's cell")
  add_test(NAME "${name}" COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${n} ${MPIEXEC_PREFLAGS}
                                  $<TARGET_FILE:masslab_halo_tests> ${MPIEXEC_POSTFLAGS})
  set_tests_properties("${name}" PROPERTIES LABELS mpi ENVIRONMENT "${masslab_mpi_environment}" TIMEOUT 120)
endforeach()

masslab_test_executable(masslab_mpi_tests mpi test_distributed_runs.cpp)
target_compile_definitions(masslab_mpi_tests PRIVATE MASSLAB_MPIEXEC="${MPIEXEC_EXECUTABLE}"
                                                     MASSLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(masslab_mpi_tests masslab)
