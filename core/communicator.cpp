// SerialCommunicator, and the choice of the world communicator (MPI only when launched by an MPI launcher).
#include "core/communicator.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#ifdef MASSLAB_HAVE_MPI
#include "core/mpi_communicator.hpp"
#endif

namespace masslab::core {

std::shared_ptr<const Communicator> SerialCommunicator::cartesian(std::vector<int>& dims,
                                                                  const std::vector<bool>& periodic) const {
  for (int& d : dims) {
    if (d > 1) throw std::invalid_argument("SerialCommunicator::cartesian: more than one rank along an axis");
    d = 1;
  }
  return std::make_shared<SerialCommunicator>(periodic);
}

std::unique_ptr<Communicator::PendingExchange> SerialCommunicator::start_exchange(
    std::span<const Transfer> transfers) const {
  struct Done final : PendingExchange {
    void wait() override {}
  };
  for (const Transfer& r : transfers) {
    if (r.receive.empty() || r.peer == kNoRank) continue;
    const auto s = std::find_if(transfers.begin(), transfers.end(), [&](const Transfer& t) {
      return t.peer != kNoRank && t.tag == r.tag && !t.send.empty();
    });
    if (s == transfers.end() || s->send.size() != r.receive.size())
      throw std::logic_error("SerialCommunicator::exchange: no send of the size of a receive");
    std::copy(s->send.begin(), s->send.end(), r.receive.begin());
  }
  return std::make_unique<Done>();
}

bool mpi_available() {
#ifdef MASSLAB_HAVE_MPI
  return true;
#else
  return false;
#endif
}

std::shared_ptr<const Communicator> world_communicator([[maybe_unused]] int* argc,
                                                       [[maybe_unused]] char*** argv) {
#ifdef MASSLAB_HAVE_MPI
  // Open MPI, MPICH and Slurm set these in every rank they start. Without a launcher, MPI_Init would start a
  // singleton runtime (a tenth of a second and more) for nothing.
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"})
    if (std::getenv(v)) return mpi_world_communicator(argc, argv);
#endif
  return std::make_shared<SerialCommunicator>();
}

}  // namespace masslab::core
