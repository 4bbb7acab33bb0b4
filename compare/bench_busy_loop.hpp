// A competing process for `masslab bench --throughput --loaded` (issue 10): a forked child that spins on one
// CPU, as another user's job holding a core would. It ends by itself after a time limit, dies with its parent
// (PR_SET_PDEATHSIG), takes the default action on SIGINT and SIGTERM (a Ctrl-C at the terminal reaches the
// whole process group), and the destructor kills and reaps it: it is never left behind, on success, on an
// exception or on a signal.
#pragma once

#include <sched.h>
#include <sys/types.h>

#include <optional>
#include <vector>

namespace masslab::compare {

class BusyLoop {
 public:
  // Spins for at most limit_s seconds; pinned to `cpu` when given. Throws std::runtime_error if fork fails.
  BusyLoop(double limit_s, std::optional<int> cpu);
  ~BusyLoop();
  BusyLoop(const BusyLoop&) = delete;
  BusyLoop& operator=(const BusyLoop&) = delete;

  // Whether the child still spins (false once its time limit ended it).
  bool running();
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
};

// The CPUs of `masslab bench --loaded`: with two or more allowed, the benchmark keeps two of them (all its
// threads, for as long as the object lives) and the busy loop takes the second, so that any machine shows the
// case of a 2-core machine with one core busy. With one CPU allowed nothing is pinned.
class LoadedCpus {
 public:
  LoadedCpus();
  ~LoadedCpus();
  LoadedCpus(const LoadedCpus&) = delete;
  LoadedCpus& operator=(const LoadedCpus&) = delete;

  // The busy loop's CPU, and the benchmark's two; empty when nothing was pinned.
  std::optional<int> busy_cpu() const { return busy_cpu_; }
  const std::vector<int>& bench_cpus() const { return bench_cpus_; }

 private:
  std::optional<int> busy_cpu_;
  std::vector<int> bench_cpus_;
  cpu_set_t saved_{};  // the mask of the calling thread before, given back to every thread
};

}  // namespace masslab::compare
