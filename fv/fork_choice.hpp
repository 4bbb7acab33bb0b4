// Whether a repeated parallel region pays for its threads, decided by timing it both ways (issue 10, "threads
// that never lose"). A finite-volume stage gives the same bits on any number of threads (its blocks depend on
// the grid only), so the choice changes its speed alone. A fixed work threshold cannot serve every host: with
// passive waiting a parallel region costs a sleep and a wake-up of each thread, and on this project's 2-vCPU
// VMs a 32^3 donor stage ran 1.39x faster on 2 threads than on 1 on one host and 0.75x on another (AMD Zen
// 5), while WENO5-Z gained on both. After a first call that forks and is not timed (it pays for first
// touches), kTrials calls alternate between forking and this thread alone; then the way whose fastest call
// was faster is kept, and both are timed again every kPeriod calls, so that a run follows a machine that gets
// busy or idle (a busy core makes the fork wait for its thread). A trial costs at most kTrials / 2 calls of
// the slower way in kPeriod.
#pragma once

#include <algorithm>
#include <limits>

namespace masslab::fv {

class ForkChoice {
 public:
  static constexpr long kTrials = 8;    // calls a trial, alternating: 4 forked, 4 on one thread
  static constexpr long kPeriod = 500;  // calls from one trial's start to the next

  enum class Mode { kNever, kTimed, kAlways };
  explicit ForkChoice(Mode mode = Mode::kNever) : mode_(mode) {}

  // Whether the next call forks.
  bool fork() const {
    if (mode_ != Mode::kTimed) return mode_ == Mode::kAlways;
    return first_ || (calls_ < kTrials ? calls_ % 2 == 0 : forks_);
  }
  // Whether the next call's time is read (a trial's call): record() of any other call may pass 0, so that a
  // call outside the trials reads no clock.
  bool timing() const { return mode_ == Mode::kTimed && !first_ && calls_ < kTrials; }
  // The seconds the call just made took (fork() told how it ran); called after every call in kTimed mode.
  void record(double seconds) {
    if (first_) {
      first_ = false;
      return;
    }
    if (mode_ == Mode::kTimed) {
      if (calls_ < kTrials) {
        double& best = fastest_[calls_ % 2 == 0 ? 1 : 0];
        best = std::min(best, seconds);
        if (calls_ + 1 == kTrials) forks_ = fastest_[1] <= fastest_[0];
      }
      if (++calls_ == kPeriod) {
        calls_ = 0;
        fastest_[0] = fastest_[1] = std::numeric_limits<double>::infinity();
      }
    }
  }
  Mode mode() const { return mode_; }

 private:
  Mode mode_;
  long calls_ = 0;  // since the last trial began
  double fastest_[2] = {std::numeric_limits<double>::infinity(),
                        std::numeric_limits<double>::infinity()};  // one thread, forked
  bool forks_ = true;
  bool first_ = true;  // the first call, not timed
};

}  // namespace masslab::fv
