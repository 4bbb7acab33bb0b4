// MpiCommunicator: core::Communicator on an MPI communicator.
#include "core/mpi_communicator.hpp"

#include <mpi.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace masslab::core {

namespace {

void check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw std::runtime_error(std::string("MPI error in ") + what);
}

class MpiCommunicator final : public Communicator {
 public:
  // Takes ownership of `comm` unless it is MPI_COMM_WORLD.
  explicit MpiCommunicator(MPI_Comm comm) : comm_(comm) {
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
  }
  ~MpiCommunicator() override {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (comm_ != MPI_COMM_WORLD && !finalized) MPI_Comm_free(&comm_);
  }
  MpiCommunicator(const MpiCommunicator&) = delete;
  MpiCommunicator& operator=(const MpiCommunicator&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }

  void sum(std::span<ExactSum> sums) const override {
    std::vector<std::int64_t> w(sums.size() * ExactSum::kWords);
    for (std::size_t i = 0; i < sums.size(); ++i) {
      const auto words = sums[i].words();
      std::copy(words.begin(), words.end(), w.begin() + static_cast<std::ptrdiff_t>(i * ExactSum::kWords));
    }
    check(MPI_Allreduce(MPI_IN_PLACE, w.data(), static_cast<int>(w.size()), MPI_INT64_T, MPI_SUM, comm_),
          "MPI_Allreduce (exact sums)");
    for (std::size_t i = 0; i < sums.size(); ++i) {
      ExactSum::Words words;
      std::copy_n(w.begin() + static_cast<std::ptrdiff_t>(i * ExactSum::kWords), ExactSum::kWords,
                  words.begin());
      sums[i] = ExactSum::from_words(words);
    }
  }
  void sum(std::span<long> values) const override {
    check(
        MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_LONG, MPI_SUM, comm_),
        "MPI_Allreduce (sum)");
  }
  void max(std::span<double> values) const override {
    check(MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_MAX,
                        comm_),
          "MPI_Allreduce (max)");
  }
  std::string broadcast(const std::string& text) const override {
    long n = static_cast<long>(text.size());
    check(MPI_Bcast(&n, 1, MPI_LONG, 0, comm_), "MPI_Bcast");
    std::string out = rank_ == 0 ? text : std::string(static_cast<std::size_t>(n), '\0');
    check(MPI_Bcast(out.data(), static_cast<int>(n), MPI_CHAR, 0, comm_), "MPI_Bcast");
    return out;
  }
  std::vector<double> gather(std::span<const double> local) const override {
    int n = static_cast<int>(local.size());
    std::vector<int> counts(rank_ == 0 ? size_ : 0), displs(counts.size());
    check(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_), "MPI_Gather");
    std::vector<double> out;
    if (rank_ == 0) {
      int total = 0;
      for (int r = 0; r < size_; ++r) displs[r] = total, total += counts[r];
      out.resize(static_cast<std::size_t>(total));
    }
    check(MPI_Gatherv(local.data(), n, MPI_DOUBLE, out.data(), counts.data(), displs.data(), MPI_DOUBLE, 0,
                      comm_),
          "MPI_Gatherv");
    return out;
  }

  std::shared_ptr<const Communicator> cartesian(std::vector<int>& dims,
                                                const std::vector<bool>& periodic) const override {
    const int nd = static_cast<int>(dims.size());
    // MPI_Dims_create gives its counts in non-increasing order: asked in reversed axis order, the most ranks go
    // to the last axis, whose faces are whole contiguous planes and leave the x rows whole.
    std::reverse(dims.begin(), dims.end());
    check(MPI_Dims_create(size_, nd, dims.data()), "MPI_Dims_create");
    std::reverse(dims.begin(), dims.end());
    std::vector<int> periods(periodic.begin(), periodic.end());
    MPI_Comm cart = MPI_COMM_NULL;
    check(MPI_Cart_create(comm_, nd, dims.data(), periods.data(), 0, &cart), "MPI_Cart_create");
    auto c = std::make_shared<MpiCommunicator>(cart);
    c->dims_ = nd;
    return c;
  }
  std::vector<int> coords() const override {
    std::vector<int> c(static_cast<std::size_t>(dims_), 0);
    if (dims_ > 0) check(MPI_Cart_coords(comm_, rank_, dims_, c.data()), "MPI_Cart_coords");
    return c;
  }
  int shift(int axis, int direction) const override {
    int source = MPI_PROC_NULL, dest = MPI_PROC_NULL;
    check(MPI_Cart_shift(comm_, axis, direction, &source, &dest), "MPI_Cart_shift");
    return dest == MPI_PROC_NULL ? kNoRank : dest;
  }
  const void* native_handle() const override { return &comm_; }
  std::unique_ptr<PendingExchange> start_exchange(std::span<const Transfer> transfers) const override {
    struct Requests final : PendingExchange {
      std::vector<MPI_Request> requests;
      ~Requests() override {
        if (!requests.empty()) MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
      }
      void wait() override {
        check(MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
        requests.clear();
      }
    };
    auto pending = std::make_unique<Requests>();
    auto& requests = pending->requests;
    requests.reserve(2 * transfers.size());
    for (const Transfer& t : transfers)
      if (t.peer != kNoRank && !t.receive.empty()) {
        requests.emplace_back();
        check(MPI_Irecv(t.receive.data(), static_cast<int>(t.receive.size()), MPI_DOUBLE, t.peer, t.tag, comm_,
                        &requests.back()),
              "MPI_Irecv");
      }
    for (const Transfer& t : transfers)
      if (t.peer != kNoRank && !t.send.empty()) {
        requests.emplace_back();
        check(MPI_Isend(t.send.data(), static_cast<int>(t.send.size()), MPI_DOUBLE, t.peer, t.tag, comm_,
                        &requests.back()),
              "MPI_Isend");
      }
    return pending;
  }

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1, dims_ = 0;
};

void finalize_at_exit() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

}  // namespace

std::shared_ptr<const Communicator> mpi_world_communicator(int* argc, char*** argv) {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized) {
    int provided = 0;
    check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    std::atexit(finalize_at_exit);
  }
  static_assert(sizeof(long) == 8, "MPI_LONG sums assume 64-bit long");
  return std::make_shared<MpiCommunicator>(MPI_COMM_WORLD);
}

}  // namespace masslab::core
