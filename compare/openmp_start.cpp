// OpenMP's default wait policy, set before the runtime starts: by a library constructor, else by executing the
// program again (see the header).
#include "compare/openmp_start.hpp"

#include <dlfcn.h>
#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <cstdlib>

namespace masslab::compare {

namespace {

// The same program again (same pid, same arguments: /proc/self/exe), with OMP_WAIT_POLICY set; returns only if
// the exec failed, with the variable removed (this process keeps libgomp's default, and says so).
void execute_again(char** argv) {
  // The path of this executable as the kernel knows it (argv[0] may be a name found on PATH, or relative).
  std::array<char, 4096> self{};
  const ssize_t n = ::readlink("/proc/self/exe", self.data(), self.size() - 1);
  if (n > 0 && argv != nullptr && argv[0] != nullptr) ::execv(self.data(), argv);
  ::unsetenv("OMP_WAIT_POLICY");
}

}  // namespace

void adopt_default_wait_policy(char** argv) {
  // What libmasslab_openmp_policy.so's constructor did (compare/openmp_policy_constructor.cpp), where the
  // program was linked with it: 0 the user chose, 1 set before libgomp started, 2 set too late, 3 setenv failed.
  using State = int (*)();
  const auto state = reinterpret_cast<State>(::dlsym(RTLD_DEFAULT, "masslab_openmp_policy_state"));
  switch (state ? state() : -1) {
    case 2:
      execute_again(argv);  // the variable is set: the second start finds it
      return;
    case -1:  // no such library: set the variable and execute again
      if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;  // the user's choice wins
      if (::setenv("OMP_WAIT_POLICY", kDefaultWaitPolicy, 0) != 0) return;
      execute_again(argv);
      return;
    default:
      return;
  }
}

std::string wait_policy() {
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  const char* spin = std::getenv("GOMP_SPINCOUNT");
  if (!policy && !spin) return "libgomp default (spin about 3 ms)";
  std::string s = policy ? fmt::format("OMP_WAIT_POLICY={}", policy) : std::string();
  if (spin) s += fmt::format("{}GOMP_SPINCOUNT={}", policy ? " " : "", spin);
  return s;
}

}  // namespace masslab::compare
