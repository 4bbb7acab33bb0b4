// The busy-loop child and the CPU pinning of `masslab bench --loaded` (see the header).
#include "compare/bench_busy_loop.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace masslab::compare {
namespace {

// Gives every thread of this process (the OpenMP pool included, if it exists already) the mask `set`;
// threads made later inherit it from the calling thread.
void set_all_threads(const cpu_set_t& set) {
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    const pid_t tid = static_cast<pid_t>(std::stol(task.path().filename().string()));
    ::sched_setaffinity(tid, sizeof set, &set);  // a thread that ended meanwhile: nothing to do
  }
  ::sched_setaffinity(0, sizeof set, &set);
}

// The child: only async-signal-safe calls after fork (the parent may run OpenMP threads).
[[noreturn]] void spin(double limit_s, std::optional<int> cpu, pid_t parent) {
  struct sigaction action {};
  action.sa_handler = SIG_DFL;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) ::_exit(0);  // the parent died before prctl took effect
  if (cpu) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(*cpu, &one);
    ::sched_setaffinity(0, sizeof one, &one);
  }
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  const double end = static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec) + limit_s;
  volatile unsigned long work = 0;
  for (;;) {
    for (int k = 0; k < (1 << 20); ++k) work = work + 1;
    ::clock_gettime(CLOCK_MONOTONIC, &now);
    if (static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec) > end) ::_exit(0);
  }
}

}  // namespace

BusyLoop::BusyLoop(double limit_s, std::optional<int> cpu) {
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error(std::string("bench --loaded: fork failed: ") + std::strerror(errno));
  if (pid_ == 0) spin(limit_s, cpu, parent);
}

BusyLoop::~BusyLoop() {
  if (pid_ <= 0 || reaped_) return;
  ::kill(pid_, SIGKILL);
  while (::waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
  }
}

bool BusyLoop::running() {
  if (reaped_) return false;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == pid_ || (r < 0 && errno == ECHILD)) reaped_ = true;
  return !reaped_;
}

LoadedCpus::LoadedCpus() {
  CPU_ZERO(&saved_);
  if (::sched_getaffinity(0, sizeof saved_, &saved_) != 0) return;
  for (int cpu = 0; cpu < CPU_SETSIZE && bench_cpus_.size() < 2; ++cpu)
    if (CPU_ISSET(cpu, &saved_)) bench_cpus_.push_back(cpu);
  if (bench_cpus_.size() < 2) {
    bench_cpus_.clear();
    return;
  }
  cpu_set_t two;
  CPU_ZERO(&two);
  for (int cpu : bench_cpus_) CPU_SET(cpu, &two);
  set_all_threads(two);
  busy_cpu_ = bench_cpus_[1];
}

LoadedCpus::~LoadedCpus() {
  if (busy_cpu_) set_all_threads(saved_);
}

}  // namespace masslab::compare
