// OpenMP's default wait policy, set before the runtime starts by executing the program again (see the
// header).
#include "compare/openmp_start.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <cstdlib>

namespace masslab::compare {

void adopt_default_wait_policy(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;  // the user's choice wins
  // The path of this executable as the kernel knows it (argv[0] may be a name found on PATH, or relative).
  std::array<char, 4096> self{};
  const ssize_t n = ::readlink("/proc/self/exe", self.data(), self.size() - 1);
  if (n <= 0 || argv == nullptr || argv[0] == nullptr) return;
  if (::setenv("OMP_WAIT_POLICY", kDefaultWaitPolicy, 0) != 0) return;
  ::execv(self.data(), argv);
  ::unsetenv("OMP_WAIT_POLICY");  // exec failed: this process keeps libgomp's default, and says so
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
