// ARKODE adapter: our ButcherTableau handed to ARKStep (explicit part only, fe = f, fi = NULL); the caller's
// y is always the state advanced (ARKStepReset whenever it is not exactly where ARKODE stopped). Reference:
// Reynolds et al., ACM TOMS 49:2 (2023); SUNDIALS 6.4 ARKODE user guide (ARKStep, ARKStepReset).
#include "core/arkode_integrator.hpp"

#include <arkode/arkode.h>
#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_butcher.h>
#include <nvector/nvector_serial.h>
#ifdef MASSLAB_HAVE_MPI
#include <mpi.h>
#include <nvector/nvector_mpiplusx.h>
#endif
#include <sundials/sundials_context.h>
#include <sundials/sundials_types.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace masslab::core {
namespace {

struct ContextDeleter {
  void operator()(SUNContext c) const { SUNContext_Free(&c); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct TableDeleter {
  void operator()(ARKodeButcherTable b) const { ARKodeButcherTable_Free(b); }
};
struct MemoryDeleter {
  void operator()(void* mem) const { ARKStepFree(&mem); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using TablePtr = std::unique_ptr<std::remove_pointer_t<ARKodeButcherTable>, TableDeleter>;
using MemoryPtr = std::unique_ptr<void, MemoryDeleter>;

std::string flag_name(int flag) {
  // ARKStepGetReturnFlagName returns a malloc'd string.
  char* s = ARKStepGetReturnFlagName(flag);
  std::string name = s ? s : "unknown";
  std::free(s);
  return name;
}

// Row-major copies: ARKodeButcherTable_Create copies its inputs, so these may be temporaries.
TablePtr make_table(const ButcherTableau& t, bool with_embedding) {
  const int s = t.stages();
  std::vector<sunrealtype> a(static_cast<std::size_t>(s) * s), b(s), c(s), d(s);
  for (int i = 0; i < s; ++i) {
    for (int j = 0; j < s; ++j) a[static_cast<std::size_t>(i) * s + j] = t.a(i, j);
    b[i] = t.b[i];
    c[i] = t.c[i];
    if (with_embedding) d[i] = t.b_embedded[i];
  }
  const int p = with_embedding ? t.embedded_order : 0;
  TablePtr table(ARKodeButcherTable_Create(s, t.order, p, c.data(), a.data(), b.data(),
                                           with_embedding ? d.data() : nullptr));
  if (!table) throw std::runtime_error("ARKodeButcherTable_Create failed for tableau '" + t.name + "'");
  return table;
}

// sum_i (x_i w_i)^2 over two serial vectors, exact.
ExactSum weighted_squares(N_Vector x, N_Vector w) {
  const sunindextype n = N_VGetLength_Serial(x);
  const double* xd = N_VGetArrayPointer_Serial(x);
  const double* wd = N_VGetArrayPointer_Serial(w);
  ExactSum s;
  for (sunindextype i = 0; i < n; ++i) {
    const double p = xd[i] * wd[i];
    s.add(p * p);
  }
  return s;
}

// sqrt(sum_i (x_i w_i)^2 / N) with the sum exact: N_VWrmsNorm of one process.
sunrealtype exact_wrms_norm_serial(N_Vector x, N_Vector w) {
  return std::sqrt(weighted_squares(x, w).value() / static_cast<double>(N_VGetLength_Serial(x)));
}

#ifdef MASSLAB_HAVE_MPI
// The same over the ranks of an MPIPlusX vector: the local exact sums reduced word by word, N global.
sunrealtype exact_wrms_norm_mpi(N_Vector x, N_Vector w) {
  ExactSum::Words words = weighted_squares(N_VGetLocalVector_MPIPlusX(x), N_VGetLocalVector_MPIPlusX(w)).words();
  MPI_Allreduce(MPI_IN_PLACE, words.data(), ExactSum::kWords, MPI_INT64_T, MPI_SUM,
                *static_cast<MPI_Comm*>(N_VGetCommunicator(x)));
  return std::sqrt(ExactSum::from_words(words).value() / static_cast<double>(N_VGetLength(x)));
}
#endif

}  // namespace

struct ArkodeIntegrator::Sundials {
  RhsFunction rhs;
  std::size_t size = 0;
  long evaluations = 0;
  std::exception_ptr rhs_error;  // an exception must not unwind through C frames: kept and rethrown
  std::string message;           // the errors SUNDIALS reported through the handler since the last throw
  // Set when ARKODE warns that t + h == t. It then goes on taking steps that do not advance time (seen with a
  // right-hand side that turns NaN past some time) until the step limit: here the next f call fails instead.
  bool stalled = false;
  // Fixed step: the time and state the last successful step() returned, which ARKODE holds as (tn, yn).
  bool state_current = false;
  double last_t = 0;
  std::vector<double> last_y;
  // Declaration order is destruction order reversed: memory, vector, table, then the context they all use.
  ContextPtr context;
  TablePtr table;
  VectorPtr local;        // wraps the caller's array (no copy); its data pointer is set at each call
  VectorPtr distributed;  // more than one rank: the MPIPlusX vector over `local`
  N_Vector state() const { return distributed ? distributed.get() : local.get(); }  // what ARKODE steps
  MemoryPtr memory;

  void check(int flag, const char* function) {
    if (flag >= 0) return;
    if (rhs_error) {
      std::exception_ptr e = rhs_error;
      rhs_error = nullptr;
      std::rethrow_exception(e);
    }
    std::string what =
        std::string(function) + " failed with flag " + std::to_string(flag) + " (" + flag_name(flag) + ")";
    if (stalled) what += ", stopped by masslab: the step size underflowed";
    stalled = false;
    if (!message.empty()) what += ": " + message;
    message.clear();
    throw std::runtime_error(what);
  }
  // Forgets what an earlier call left behind (a warning followed by success leaves a message).
  void begin_call() {
    message.clear();
    stalled = false;
    rhs_error = nullptr;
  }
  void bind(std::span<double> values) {
    if (values.size() != size)
      throw std::invalid_argument("ArkodeIntegrator: state has " + std::to_string(values.size()) +
                                  " values, integrator was built for " + std::to_string(size));
    N_VSetArrayPointer(values.data(), local.get());
  }
  // True when (t, y) is exactly the state the last step() returned. ARKODE's own current state cannot be
  // asked: during ARKStepEvolve it uses the output vector (the caller's array) as its ycur.
  bool continues(double t, std::span<const double> values) const {
    return state_current && t == last_t && std::equal(values.begin(), values.end(), last_y.begin());
  }
  // Unbinds on every exit, so the vector never keeps a pointer into an array the caller may free.
  struct Binding {
    Sundials& s;
    Binding(Sundials& owner, std::span<double> values) : s(owner) { s.bind(values); }
    ~Binding() { N_VSetArrayPointer(nullptr, s.local.get()); }
    Binding(const Binding&) = delete;
    Binding& operator=(const Binding&) = delete;
  };

  static int rhs_function(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
    auto* self = static_cast<Sundials*>(user_data);
    if (self->stalled) return -1;
    try {
      ++self->evaluations;
      self->rhs(t, std::span<const double>(N_VGetArrayPointer(y), self->size),
                std::span<double>(N_VGetArrayPointer(ydot), self->size));
      return 0;
    } catch (...) {
      self->rhs_error = std::current_exception();
      return -1;  // negative: unrecoverable, ARKStepEvolve returns at once
    }
  }

  // Replaces SUNDIALS' printing to stderr: warnings are dropped, errors become the exception's message.
  static void error_handler(int error_code, const char* module, const char* function, char* msg,
                            void* user_data) {
    auto* self = static_cast<Sundials*>(user_data);
    if (error_code >= 0) {  // ARK_WARNING is positive
      if (msg && std::strstr(msg, "t + h = t")) {
        self->stalled = true;
        self->message += (self->message.empty() ? "" : "; ") + std::string(msg);
      }
      return;
    }
    // One failure is often reported at two levels (the cause, then "Error in initialization ..."): keep both.
    if (!self->message.empty()) self->message += "; ";
    self->message +=
        std::string(module ? module : "") + "::" + (function ? function : "") + ": " + (msg ? msg : "");
  }
};

ArkodeIntegrator::ArkodeIntegrator(ButcherTableau tableau, RhsFunction rhs, std::size_t size, bool adaptive,
                                   double rtol, double atol, std::shared_ptr<const Communicator> communicator)
    : tableau_(std::move(tableau)), adaptive_(adaptive), sun_(std::make_unique<Sundials>()) {
  if (size == 0) throw std::invalid_argument("ArkodeIntegrator: empty state");
  if (tableau_.stages() < 1)
    throw std::invalid_argument("ArkodeIntegrator: tableau '" + tableau_.name + "' has no stages");
  if (adaptive_ && tableau_.b_embedded.size() != tableau_.b.size())
    throw std::invalid_argument("ArkodeIntegrator: adaptive stepping needs an embedded tableau, '" +
                                tableau_.name + "' has none");
  if (adaptive_ && !(rtol > 0 && atol >= 0 && std::isfinite(rtol) && std::isfinite(atol)))
    throw std::invalid_argument("ArkodeIntegrator: need rtol > 0 and atol >= 0, got rtol = " +
                                std::to_string(rtol) + ", atol = " + std::to_string(atol));
  Sundials& s = *sun_;
  s.rhs = std::move(rhs);
  s.size = size;

  SUNContext context = nullptr;
  s.check(SUNContext_Create(nullptr, &context), "SUNContext_Create");
  s.context.reset(context);
  s.table = make_table(tableau_, adaptive_);
  s.local.reset(N_VMake_Serial(static_cast<sunindextype>(size), nullptr, context));
  if (!s.local) throw std::runtime_error("N_VMake_Serial failed");
  s.local->ops->nvwrmsnorm = exact_wrms_norm_serial;  // clones copy the operations
  if (communicator && communicator->size() > 1) {
#ifdef MASSLAB_HAVE_MPI
    const auto* comm = static_cast<const MPI_Comm*>(communicator->native_handle());
    s.distributed.reset(N_VMake_MPIPlusX(*comm, s.local.get(), context));
    if (!s.distributed) throw std::runtime_error("N_VMake_MPIPlusX failed");
    s.distributed->ops->nvwrmsnorm = exact_wrms_norm_mpi;
#else
    throw std::logic_error("ArkodeIntegrator: a distributed state needs a build with MPI");
#endif
  }

  // ARKStepCreate copies y0 into its own state, so a zero vector serves; every call resets (t, y) anyway.
  std::vector<double> zero(size, 0.0);
  {
    Sundials::Binding bound(s, zero);
    s.memory.reset(ARKStepCreate(&Sundials::rhs_function, nullptr, 0.0, s.state(), context));
  }
  if (!s.memory) throw std::runtime_error("ARKStepCreate failed");
  void* mem = s.memory.get();
  s.check(ARKStepSetUserData(mem, &s), "ARKStepSetUserData");
  s.check(ARKStepSetErrHandlerFn(mem, &Sundials::error_handler, &s), "ARKStepSetErrHandlerFn");
  // Lagrange: no extra f(t_{n+1}, y_{n+1}) per step, and output at the stop time is y_{n+1} itself.
  s.check(ARKStepSetInterpolantType(mem, ARK_INTERP_LAGRANGE), "ARKStepSetInterpolantType");
  s.check(
      ARKStepSetTables(mem, tableau_.order, adaptive_ ? tableau_.embedded_order : 0, nullptr, s.table.get()),
      "ARKStepSetTables");
  s.check(ARKStepSetMaxNumSteps(mem, kMaxSteps), "ARKStepSetMaxNumSteps");
  if (adaptive_) s.check(ARKStepSStolerances(mem, rtol, atol), "ARKStepSStolerances");
}

ArkodeIntegrator::~ArkodeIntegrator() = default;

std::unique_ptr<ArkodeIntegrator> ArkodeIntegrator::fixed_step(ButcherTableau tableau, RhsFunction rhs,
                                                               std::size_t size) {
  return std::unique_ptr<ArkodeIntegrator>(
      new ArkodeIntegrator(std::move(tableau), std::move(rhs), size, false, 0, 0, nullptr));
}

std::unique_ptr<ArkodeIntegrator> ArkodeIntegrator::adaptive_step(ButcherTableau tableau, RhsFunction rhs,
                                                                  std::size_t size, double rtol,
                                                                  double atol,
                                                                  std::shared_ptr<const Communicator> communicator) {
  return std::unique_ptr<ArkodeIntegrator>(
      new ArkodeIntegrator(std::move(tableau), std::move(rhs), size, true, rtol, atol, std::move(communicator)));
}

std::string ArkodeIntegrator::name() const {
  return "arkode(" + tableau_.name + ")";
}

long ArkodeIntegrator::rhs_evaluations() const {
  return sun_->evaluations;
}

void ArkodeIntegrator::step(std::span<double> y, double t, double dt) {
  if (adaptive_) throw std::logic_error(name() + " is adaptive: call evolve()");
  if (!(dt != 0 && std::isfinite(dt) && std::isfinite(t)))
    throw std::invalid_argument(name() + ": step needs a finite non-zero dt and finite t, got t = " +
                                std::to_string(t) + ", dt = " + std::to_string(dt));
  Sundials& s = *sun_;
  void* mem = s.memory.get();
  s.begin_call();
  Sundials::Binding bound(s, y);
  // ARKStepReset costs one extra f(t, y) in SUNDIALS 6.4.1 (the start-of-integration RHS is not reused as the
  // first stage), so reset only when (t, y) is not exactly where ARKODE stands; the step is the same either
  // way.
  if (!s.continues(t, y)) s.check(ARKStepReset(mem, t, s.state()), "ARKStepReset");
  s.state_current = false;
  s.check(ARKStepSetFixedStep(mem, dt), "ARKStepSetFixedStep");
  const double t1 = t + dt;
  // The stop time pins the end point: without it a step could end a rounding error away from t + dt.
  s.check(ARKStepSetStopTime(mem, t1), "ARKStepSetStopTime");
  sunrealtype reached = t;
  s.check(ARKStepEvolve(mem, t1, s.state(), &reached, ARK_ONE_STEP), "ARKStepEvolve");
  if (reached != t1)
    throw std::runtime_error(name() + ": ARKStepEvolve stopped at t = " + std::to_string(reached) +
                             " instead of t + dt = " + std::to_string(t1));
  s.last_y.assign(y.begin(), y.end());
  s.last_t = t1;
  s.state_current = true;
}

long ArkodeIntegrator::evolve(std::span<double> y, double t0, double t1) {
  if (!adaptive_) return TimeIntegrator::evolve(y, t0, t1);
  if (!(std::isfinite(t0) && std::isfinite(t1)))
    throw std::invalid_argument(name() + ": evolve needs finite times, got t0 = " + std::to_string(t0) +
                                ", t1 = " + std::to_string(t1));
  if (t1 == t0) return 0;
  Sundials& s = *sun_;
  void* mem = s.memory.get();
  s.begin_call();
  Sundials::Binding bound(s, y);
  s.check(ARKStepReset(mem, t0, s.state()), "ARKStepReset");
  // ARKStepReset would keep the last step size, often one clipped to reach the previous stop time; a fresh
  // estimate makes every call independent of the ones before and, measured (Dormand-Prince, rtol 1e-10),
  // takes fewer steps than carrying the old size over (117 against 135 on the second half of [0, 1]).
  s.check(ARKStepSetInitStep(mem, 0.0), "ARKStepSetInitStep");
  s.check(ARKStepSetStopTime(mem, t1), "ARKStepSetStopTime");
  long steps_before = 0, steps_after = 0;
  s.check(ARKStepGetNumSteps(mem, &steps_before), "ARKStepGetNumSteps");
  sunrealtype reached = t0;
  const int flag = ARKStepEvolve(mem, t1, s.state(), &reached, ARK_NORMAL);
  if (flag == ARK_TOO_MUCH_WORK) {
    throw std::runtime_error(
        name() + ": ARKStepEvolve failed with flag " + std::to_string(flag) + " (" + flag_name(flag) +
        "): more than " + std::to_string(kMaxSteps) + " steps without reaching t = " + std::to_string(t1) +
        " from t = " + std::to_string(t0) + " (stopped at t = " + std::to_string(reached) + ")");
  }
  s.check(flag, "ARKStepEvolve");
  s.check(ARKStepGetNumSteps(mem, &steps_after), "ARKStepGetNumSteps");
  return steps_after - steps_before;
}

}  // namespace masslab::core
