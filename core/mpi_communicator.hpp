// The MPI implementation of core::Communicator (Open MPI or MPICH): exact sums reduced word by word with
// MPI_SUM on MPI_INT64_T (core::ExactSum's normal form), maxima with MPI_MAX, MPI_Cart_create and
// MPI_Dims_create for the topology, MPI_Irecv / MPI_Isend / MPI_Waitall for a halo exchange. Built only where
// CMake finds MPI (MASSLAB_HAVE_MPI).
#pragma once

#include <memory>

#include "core/communicator.hpp"

namespace masslab::core {

// MPI_COMM_WORLD, initialised on the first call (MPI_THREAD_FUNNELED: only the thread that called it
// communicates; OpenMP threads inside a rank do not) and finalised at exit.
std::shared_ptr<const Communicator> mpi_world_communicator(int* argc, char*** argv);

}  // namespace masslab::core
