// The processes that share one run: a single process (SerialCommunicator, always available) or the ranks of
// an MPI job (core/mpi_communicator.hpp, built where CMake finds MPI). Everything a distributed solver needs
// goes through this interface, so that one code path serves both: exact sums (core::ExactSum, word by word,
// so a total does not depend on the rank count), maxima, a Cartesian topology over the ranks, and the
// neighbour transfers of a halo exchange. Every call except rank(), size(), coords() and shift() is
// collective: all ranks make it, in the same order.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/exact_sum.hpp"

namespace masslab::core {

class Communicator {
 public:
  static constexpr int kNoRank = -1;  // the neighbour beyond a side of the box that is not periodic

  // One point-to-point transfer of a halo exchange: `send` goes to `peer`, and `receive` is filled from what
  // `peer` sent with the same tag.
  struct Transfer {
    int peer = kNoRank;
    int tag = 0;
    std::span<const double> send;
    std::span<double> receive;
  };

  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;

  // In place, over all ranks.
  virtual void sum(std::span<ExactSum> sums) const = 0;  // exact: the same bits for any rank count
  virtual void sum(std::span<long> values) const = 0;
  virtual void max(std::span<double> values) const = 0;
  double max(double v) const {
    max(std::span<double>(&v, 1));
    return v;
  }
  double min(double v) const { return -max(-v); }
  bool any(bool b) const { return max(b ? 1.0 : 0.0) > 0.0; }
  long sum(long v) const {
    sum(std::span<long>(&v, 1));
    return v;
  }
  double exact_sum(const ExactSum& s) const {
    ExactSum t = s;
    sum(std::span<ExactSum>(&t, 1));
    return t.value();
  }
  // The lowest rank for which b holds, or size() where it holds nowhere.
  int first_rank_where(bool b) const { return static_cast<int>(min(b ? rank() : size())); }
  // `text` of rank 0 on every rank.
  virtual std::string broadcast(const std::string& text) const = 0;
  // Every rank's `local`, concatenated in rank order, on rank 0 (empty elsewhere).
  virtual std::vector<double> gather(std::span<const double> local) const = 0;

  // A Cartesian communicator over the same processes (MPI_Cart_create): dims[a] ranks along axis a, a zero
  // entry chosen as MPI_Dims_create chooses; on return dims holds the counts used. Ranks keep their numbers.
  virtual std::shared_ptr<const Communicator> cartesian(std::vector<int>& dims,
                                                        const std::vector<bool>& periodic) const = 0;
  // Of a Cartesian communicator: this rank's coordinates, and the neighbour `direction` (-1 or +1) steps
  // along `axis` (kNoRank past a side that is not periodic).
  virtual std::vector<int> coords() const = 0;
  virtual int shift(int axis, int direction) const = 0;
  // An exchange under way: wait() returns once every receive is filled and every send buffer may be reused.
  class PendingExchange {
   public:
    virtual ~PendingExchange() = default;
    virtual void wait() = 0;
  };
  // All receives and sends posted at once (non-blocking); the buffers must live until wait() has returned. Work
  // done between the two overlaps the transfers.
  virtual std::unique_ptr<PendingExchange> start_exchange(std::span<const Transfer> transfers) const = 0;
  void exchange(std::span<const Transfer> transfers) const { start_exchange(transfers)->wait(); }
  // The MPI_Comm of an MPI communicator (for SUNDIALS' MPI vectors), nullptr for one process.
  virtual const void* native_handle() const { return nullptr; }
};

// One process: the reductions are the identity, a Cartesian topology has one rank per axis (a periodic axis
// is its own neighbour), and an exchange with itself copies each send into the receive of the same tag.
class SerialCommunicator final : public Communicator {
 public:
  explicit SerialCommunicator(std::vector<bool> periodic = {}) : periodic_(std::move(periodic)) {}
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void sum(std::span<ExactSum>) const override {}
  void sum(std::span<long>) const override {}
  void max(std::span<double>) const override {}
  std::string broadcast(const std::string& text) const override { return text; }
  std::vector<double> gather(std::span<const double> local) const override {
    return {local.begin(), local.end()};
  }
  std::shared_ptr<const Communicator> cartesian(std::vector<int>& dims,
                                                const std::vector<bool>& periodic) const override;
  std::vector<int> coords() const override { return std::vector<int>(periodic_.size(), 0); }
  int shift(int axis, int) const override { return periodic_.at(axis) ? 0 : kNoRank; }
  // Copies at once: wait() has nothing left to do.
  std::unique_ptr<PendingExchange> start_exchange(std::span<const Transfer> transfers) const override;

 private:
  std::vector<bool> periodic_;
};

// The communicator of this process: MPI's world when the program was started by an MPI launcher (mpirun,
// mpiexec, srun: their environment says so) and MPI is built in; otherwise one process, with no MPI start-up
// cost. The first call initialises MPI; it is finalised at exit.
std::shared_ptr<const Communicator> world_communicator(int* argc, char*** argv);
// True when this build can run on MPI ranks.
bool mpi_available();

}  // namespace masslab::core
