// SphSolver: setting validation, lattice start, time stepping of positions, ln J and (continuity) densities,
// densities at output times, projection and the particle measures.
#include "sph/sph_solver.hpp"
#include "sph/parallel.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "core/make_time_integrator.hpp"
#include "core/summation.hpp"
#include "sph/density.hpp"
#include "sph/projection.hpp"
#include "core/step_plan.hpp"

namespace masslab::sph {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A search radius grown past half a periodic length (variable h in a thinning flow) is a numerical failure of the
// run, not bad input: report it with step and time.
template <class F>
void in_neighbour_search(long step, double t, F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    throw core::NumericalError(step, t, "neighbour search", e.what());
  }
}

template <int D>
core::Grid<D> projection_grid(const core::Case<D>& c, const SphSettings& s) {
  core::Index<D> n;
  for (int a = 0; a < D; ++a) n[a] = s.grid[a];
  return core::Grid<D>(c.box.lo, c.box.hi, n);
}

// The [sph] settings with the run options' resolution (the projection grid follows the particles).
template <int D>
SphSettings settings_for(const core::Case<D>& c, core::CaseSource& source, const SphRunOptions& o) {
  SphSettings s = read_sph_settings(c, source);
  if (o.resolution) {
    s.particles.assign(D, *o.resolution);
    s.grid = s.particles;
  }
  return s;
}

}  // namespace

template <int D>
SphSolver<D>::SphSolver(const core::Case<D>& c, SphRunOptions options)
    : source_(c.source),
      sph_(settings_for(c, source_, options)),
      box_(c.box),
      wrap_(c.box),
      velocity_(c.velocity),
      grid_(projection_grid(c, sph_)),
      options_(std::move(options)) {
  kernel_ = sph_.kernel_kind;
  box_fraction_ = KernelBoxFraction<D>(kernel_);
  method_ = sph_.method;
  variable_h_ = sph_.variable_h;
  shepard_ = sph_.shepard;
  dehnen_aly_ = sph_.dehnen_aly;
  h_tolerance_ = sph_.h_tolerance;
  cfl_ = sph_.cfl;
  if (sph_.particles.size() != static_cast<std::size_t>(D))
    source_.fail("sph.particles", "expected one count per axis");
  dx_ = mean_spacing(box_, sph_.particles);
  min_spacing_ = lattice_spacing(box_, sph_.particles).minCoeff();
  cell_volume_ = lattice_spacing(box_, sph_.particles).prod();
  h0_ = sph_.h_over_dx * dx_;
  eta_ = sph_.eta > 0 ? sph_.eta : sph_.h_over_dx;
  const double support = kernel_support(kernel_) * h0_;
  // Variable-h summation searches 1.25 supports of the largest h plus the skin (summation()): that reach, at the
  // lattice h, must fit too, or the first step fails in the cell list instead of here.
  const double reach = variable_h_ ? (1.25 + kSkinFraction) * support : support;
  for (int a = 0; a < D; ++a)
    if (box_.periodic(a) && reach > 0.5 * box_.length(a))
      source_.fail("sph.h_over_dx",
                    fmt::format("the kernel support {:g}{} exceeds half the periodic length {:g} of axis {}: a "
                                "particle would meet several images of one neighbour (use more particles or a "
                                "smaller h/dx)",
                                support,
                                variable_h_ ? fmt::format(" (neighbour search reach {:g} with variable h)", reach)
                                            : std::string(),
                                box_.length(a), a));
  if (dehnen_aly_) {
    if (D != 3 || !is_wendland(kernel_))
      source_.fail("sph.dehnen_aly", "the Dehnen & Aly correction is fitted for Wendland kernels in 3D only (kernel " +
                                          kernel_name(kernel_) + ", dim " + std::to_string(D) + ")");
    if (method_ != DensityMethod::kSummation)
      source_.fail("sph.dehnen_aly", "corrects the self-contribution of summation density only");
  }
  parallel_velocity_ = velocity_.name != "expr";
  divergence_free_ = velocity_.uniform || velocity_.stream_function || velocity_.vector_potential;

  // Reservoir on open sides (not walls): 1.5 supports of lattice layers outside every open side, so no particle
  // starts with a one-sided neighbourhood, plus on inflow sides the distance the inflow covers until t_end.
  LatticeSpec spec;
  spec.jitter = sph_.jitter;
  spec.seed = sph_.seed;
  spec.reservoir_lo.assign(D, 0);
  spec.reservoir_hi.assign(D, 0);
  const Vec<D> spacing = lattice_spacing(box_, sph_.particles);
  {
    core::Index<D> probe_cells;
    for (int a = 0; a < D; ++a) probe_cells[a] = std::min(sph_.particles[a], 64);
    const core::Grid<D> probe(box_.lo, box_.hi, probe_cells);
    Vec<D> inflow_lo = Vec<D>::Zero(), inflow_hi = Vec<D>::Zero();  // largest inflow speed through each side
    for (double t : {0.0, 0.5 * c.t_end, c.t_end})
      probe.for_each_cell([&](const core::Index<D>& i) {
        const Vec<D> u = velocity_.u(probe.center(i), t);
        for (int a = 0; a < D; ++a) {
          if (i[a] == 0) inflow_lo[a] = std::max(inflow_lo[a], u[a]);
          if (i[a] == probe_cells[a] - 1) inflow_hi[a] = std::max(inflow_hi[a], -u[a]);
        }
      });
    for (int a = 0; a < D; ++a) {
      if (box_.periodic(a)) continue;
      auto layers = [&](core::Boundary side, double inflow) {
        if (side == core::Boundary::kWall) return 0;
        const double reach = std::min(inflow * c.t_end, box_.length(a)) + 1.5 * support;
        return static_cast<int>(std::ceil(reach / spacing[a]));
      };
      spec.reservoir_lo[a] = layers(box_.boundary[a][0], inflow_lo[a]);
      spec.reservoir_hi[a] = layers(box_.boundary[a][1], inflow_hi[a]);
    }
  }
  ParticleSet<D> p = lattice_particles(box_, sph_.particles, c.rho0, c.quadrature, h0_, spec);
  n_ = p.size();
  m_ = std::move(p.m);
  rho0_x0_ = std::move(p.rho0_x0);
  h_.assign(n_, h0_);
  const bool continuity = method_ != DensityMethod::kSummation;
  y_.assign(n_ * (D + 1) + (continuity ? n_ : 0), 0.0);
  for (std::size_t i = 0; i < n_; ++i)
    for (int a = 0; a < D; ++a) y_[i * D + a] = p.x[i][a];
  if (continuity)
    for (std::size_t i = 0; i < n_; ++i) y_[n_ * (D + 1) + i] = rho0_x0_[i];
  rho_.assign(n_, 0.0);
  rho_out_.assign(n_, 0.0);

  core::IntegratorOptions io;
  io.rtol = sph_.rtol;
  io.atol = sph_.atol;
  auto f = [this](double t, std::span<const double> y, std::span<double> dydt) { rhs(t, y, dydt); };
  try {
    integrator_ = core::make_time_integrator(sph_.integrator, f, y_.size(), io);
  } catch (const std::invalid_argument& e) {
    source_.fail("sph.integrator", e.what());
  }
  if (method_ == DensityMethod::kSummation && divergence_free_)
    local_rk_ = dynamic_cast<core::ExplicitRungeKutta*>(integrator_.get());
  compute_output_density();
  particle_mass0_ = particle_mass();
  total_mass0_ = total_mass();
  // A periodic axis never leaves a particle outside (inside()) and the masses never change: on an all-periodic
  // box the sum just taken is the particle mass at any time, and the mass history reads it (a mask and a sum
  // over all particles per row cost more than the step of a uniform translation).
  all_inside_ = box_.all_periodic();
}

template <int D>
SphSolver<D>::~SphSolver() = default;

template <int D>
std::vector<double> SphSolver<D>::exact_at_samples() const {
  const auto in = inside_mask();
  const auto e = exact_density();
  std::vector<double> out;
  for (std::size_t i = 0; i < n_; ++i)
    if (in[i]) out.push_back(e[i]);
  return out;
}

template <int D>
std::vector<core::SolverExtra> SphSolver<D>::extras() const {
  const bool open = !box_.all_periodic();
  const double drift = open ? (total_mass() - total_mass0_) / total_mass0_
                            : (particle_mass() - particle_mass0_) / particle_mass0_;
  return {{"particles", static_cast<double>(n_)},
          {"volume_consistency", volume_consistency()},
          {"particle_mass_drift", drift},
          {"pair_interactions_per_s", pair_seconds_ > 0 ? pairs_ / pair_seconds_ : 0.0}};
}

template <int D>
void SphSolver<D>::save_state(std::ostream& out) const {
  core::put_tag(out, "sph");
  core::put_f64s(out, y_);
  core::put_f64s(out, integrator_->carried_rounding());  // the compensated update's carry (empty for ARKODE)
  core::put_f64s(out, h_);
  core::put_f64s(out, ln_j_at_density_);
  core::put_f64s(out, rho_);
  core::put_f64s(out, rho_out_);
  core::put_f64(out, t_);
  core::put_i64(out, steps_);
  core::put_i64(out, stage_evaluations());
  core::put_f64(out, pairs_);
  core::put_f64(out, pair_seconds_);
  core::put_u64(out, density_current_ ? 1 : 0);
  segment_.save(out);
}

template <int D>
void SphSolver<D>::load_state(std::istream& in) {
  core::expect_tag(in, "sph");
  std::vector<double> y = core::get_f64s(in, y_.size(), "particle positions, ln J and densities");
  std::vector<double> carry = core::get_f64s(in);
  if (!carry.empty() && carry.size() != y_.size())
    throw core::CheckpointError(fmt::format("{} values of carried rounding for {} unknowns", carry.size(), y_.size()));
  std::vector<double> h = core::get_f64s(in, n_, "smoothing lengths");
  std::vector<double> ln_j_at_density = core::get_f64s(in, variable_h_ ? n_ : 0, "ln J at the last density");
  std::vector<double> rho = core::get_f64s(in, n_, "densities");
  std::vector<double> rho_out = core::get_f64s(in, n_, "output densities");
  const double t = core::get_f64(in);
  const long steps = core::get_i64(in), evaluations = core::get_i64(in);
  const double pairs = core::get_f64(in), pair_seconds = core::get_f64(in);
  const bool density_current = core::get_u64(in) != 0;
  segment_.load(in);
  y_ = std::move(y);
  shape_steps_ = -1;  // other positions
  if (!carry.empty()) integrator_->set_carried_rounding(carry);
  h_ = std::move(h);
  ln_j_at_density_ = std::move(ln_j_at_density);
  rho_ = std::move(rho);
  rho_out_ = std::move(rho_out);
  t_ = t;
  steps_ = steps;
  evaluations_offset_ = evaluations - integrator_->rhs_evaluations();
  pairs_ = pairs;
  pair_seconds_ = pair_seconds;
  density_current_ = density_current;
}

template <int D>
std::unique_ptr<core::Solver<D>> SphMethod::make(const core::Case<D>& c, const core::SolverOptions& o) {
  if (o.communicator && o.communicator->size() > 1)
    throw core::DistributedUnsupported("SPH runs on one rank for now (only the finite volumes run on several)");
  SphRunOptions options;
  options.resolution = o.resolution;
  options.progress = o.progress;
  options.on_step = o.on_step;
  options.wants_state = o.wants_state;
  return std::make_unique<SphSolver<D>>(c, std::move(options));
}

template <int D>
void SphMethod::validate(const core::Case<D>& c) {
  core::CaseSource source = c.source;
  (void)read_sph_settings(c, source);  // keys, types, ranges and names
}

template <int D>
long SphSolver<D>::neighbour_builds() const {
  return list_ ? list_->builds() : 0;
}

template <int D>
void SphSolver<D>::unpack_positions(std::span<const double> y, std::vector<Vec<D>>& x) const {
  x.resize(n_);
  for (std::size_t i = 0; i < n_; ++i)
    for (int a = 0; a < D; ++a) x[i][a] = y[i * D + a];
}

template <int D>
std::vector<Vec<D>> SphSolver<D>::positions() const {
  std::vector<Vec<D>> x;
  unpack_positions(y_, x);
  return x;
}

template <int D>
void SphSolver<D>::velocities(const std::vector<Vec<D>>& x, double t) {
  u_scratch_.resize(n_);
  const long n = static_cast<long>(n_);
  if (velocity_.uniform) {
    const Vec<D> u = velocity_.u(n ? x[0] : Vec<D>::Zero(), t);
    std::fill(u_scratch_.begin(), u_scratch_.end(), u);
    return;
  }
#pragma omp parallel for schedule(static) if (parallel_velocity_ && worth_threads(n))
  for (long i = 0; i < n; ++i) u_scratch_[i] = velocity_.u(x[i], t);
}

template <int D>
void SphSolver<D>::rhs(double t, std::span<const double> y, std::span<double> dydt) {
  // One pass: positions, u (once for a uniform field), dx/dt = u and d ln J/dt = div u (0 without evaluation for
  // fields that are divergence-free by construction: uniform, stream function, vector potential).
  // The continuity pair loop reads the positions and velocities again (x_scratch_, u_scratch_); summation density
  // does not, and skips writing them (half the memory traffic of this pass).
  const bool keep = method_ != DensityMethod::kSummation;
  const long n = static_cast<long>(n_);
  if (keep) {
    x_scratch_.resize(n_);
    u_scratch_.resize(n_);
  }
  const Vec<D> uniform_u = velocity_.uniform ? velocity_.u(Vec<D>::Zero(), t) : Vec<D>::Zero();
  double* dlnj = dydt.data() + n_ * D;
  const bool light = velocity_.uniform && divergence_free_;
  if (light && !keep) {  // nothing depends on the positions: the rates only, without reading y
#pragma omp parallel for schedule(static) if (parallel_velocity_ && worth_threads_light(n))
    for (long i = 0; i < n; ++i) {
      for (int a = 0; a < D; ++a) dydt[i * D + a] = uniform_u[a];
      dlnj[i] = 0.0;
    }
    return;
  }
#pragma omp parallel for schedule(static) if (parallel_velocity_ && (light ? worth_threads_light(n) : worth_threads(n)))
  for (long i = 0; i < n; ++i) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = y[i * D + a];
    const Vec<D> u = velocity_.uniform ? uniform_u : velocity_.u(x, t);
    if (keep) {
      x_scratch_[i] = x;
      u_scratch_[i] = u;
    }
    for (int a = 0; a < D; ++a) dydt[i * D + a] = u[a];
    dlnj[i] = divergence_free_ ? 0.0 : velocity_.div(x, t);
  }
  if (!keep) return;

  const auto start = Clock::now();
  const std::span<const double> rho = y.subspan(n_ * (D + 1), n_);
  std::span<const double> h(&h0_, 1);
  double h_max = h0_;
  if (variable_h_) {
    h_scratch_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      h_scratch_[i] = eta_ * std::pow(m_[i] / rho[i], 1.0 / D);
      h_max = std::max(h_max, h_scratch_[i]);
    }
    h = h_scratch_;
  }
  const double reach = kernel_support(kernel_) * h_max;
  if (!list_) list_ = std::make_unique<NeighbourList<D>>(box_, reach * (1 + kSkinFraction));
  in_neighbour_search(steps_, t, [&] { list_->update(x_scratch_, reach, kSkinFraction * kernel_support(kernel_) * h0_); });
  pairs_ += static_cast<double>(continuity_rate<D>(kernel_, method_ == DensityMethod::kContinuityCorrected, *list_,
                                                   x_scratch_, u_scratch_, m_, rho, h,
                                                   dydt.subspan(n_ * (D + 1), n_)));
  pair_seconds_ += seconds_since(start);
}

template <int D>
void SphSolver<D>::local_rates(double t, long lo, std::span<const double> y, std::span<double> dydt) const {
  // rhs() on the positions of whole particles: dx/dt = u (ln J, of rate 0 under a field that
  // keeps volumes, is not stepped).
  const long m = static_cast<long>(y.size());
  if (velocity_.uniform) {
    // The same u for every particle: written 4 particles (4 D values) at a time from a pattern, in loops that
    // vectorise.
    const Vec<D> u = velocity_.u(Vec<D>::Zero(), t);
    constexpr long kGroup = 4 * D;
    std::array<double, kGroup> pattern;
    for (long j = 0; j < kGroup; ++j) pattern[j] = u[j % D];
    long k = 0;
    for (; k + kGroup <= m; k += kGroup)
      for (long j = 0; j < kGroup; ++j) dydt[k + j] = pattern[j];
    for (; k < m; ++k) dydt[k] = pattern[k % D];
    return;
  }
  if (velocity_.time_factor && shape_steps_ == steps_ && t == t_ && y.data() == y_.data() + lo) {
    // The first stage of a step, at the state whose u(x, 0) the step's CFL probes left in shape_: u(x, t) is
    // u(x, 0) g(t) bit for bit, with no field evaluation.
    const double g = velocity_.time_factor(t);
    for (long k = 0; k < m; k += D) {
      const Vec<D> u = shape_[static_cast<std::size_t>((lo + k) / D)] * g;
      for (int a = 0; a < D; ++a) dydt[k + a] = u[a];
    }
    return;
  }
  for (long k = 0; k < m; k += D) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = y[k + a];
    const Vec<D> u = velocity_.u(x, t);
    for (int a = 0; a < D; ++a) dydt[k + a] = u[a];
  }
}

template <int D>
double SphSolver<D>::max_speed(double t) {
  if (velocity_.uniform) {  // every particle has velocities()'s u at the first one: no pass over them
    Vec<D> x0 = Vec<D>::Zero();
    for (int a = 0; a < D && n_ > 0; ++a) x0[a] = y_[a];
    return n_ > 0 ? velocity_.u(x0, t).norm() : 0.0;
  }
  std::vector<Vec<D>>& x = x_scratch_;  // rhs() fills it again before it reads it
  if (velocity_.time_factor) {
    // A separable field, u(x, t) = u(x, 0) g(t) bit for bit: the particles' u(x, 0) once for the positions of
    // this step, then each of the CFL step's probe times (five a step) scales them, with no field evaluation.
    if (shape_steps_ != steps_) {
      unpack_positions(y_, x);
      const long n = static_cast<long>(n_);
      shape_.resize(n_);
      if (velocity_.shape) {
#pragma omp parallel for schedule(static) if (parallel_velocity_ && worth_threads(n))
        for (long i = 0; i < n; ++i) shape_[i] = velocity_.shape(x[i]);
      } else {
        velocities(x, 0.0);
        shape_.swap(u_scratch_);
      }
      shape_steps_ = steps_;
    }
    const double g = velocity_.time_factor(t);
    double v = 0;
    for (const auto& u : shape_) v = std::max(v, (u * g).norm());
    return v;
  }
  unpack_positions(y_, x);
  velocities(x, t);
  double v = 0;
  for (const auto& u : u_scratch_) v = std::max(v, u.norm());
  return v;
}

template <int D>
void SphSolver<D>::wrap_positions() {
  bool any_periodic = false;
  for (int a = 0; a < D; ++a) any_periodic = any_periodic || box_.periodic(a);
  if (!any_periodic) return;
  const long n = static_cast<long>(n_), chunk = static_cast<long>(PeriodicWrap<D>::kParticles);
  const long chunks = (n + chunk - 1) / chunk;
#pragma omp parallel for schedule(static) if (worth_threads_light(n))
  for (long b = 0; b < chunks; ++b)
    wrap_(std::span<double>(y_.data() + b * chunk * D,
                            static_cast<std::size_t>(std::min(chunk, n - b * chunk) * D)));
}

template <int D>
void SphSolver<D>::advance_to(double t_end) {
  if (t_end < t_) throw std::invalid_argument("SphSolver::advance_to: time runs forward only");
  if (t_end == t_) {
    if (!density_current_) compute_output_density();
    return;
  }
  const bool continuity = method_ != DensityMethod::kSummation;
  if (integrator_->adaptive()) {
    steps_ += integrator_->evolve(y_, t_, t_end);
    t_ = t_end;
    wrap_positions();
    compute_output_density();
    if (options_.on_step) options_.on_step(t_);
    return;
  }
  // The rule of the grid solvers (core::cfl_step): a field that is still at the step's start (a reversing swirl
  // at T/2) must not hand out one huge step; rate = max |u| / spacing.
  auto cfl_dt = [&](double t) {
    return core::cfl_step([&](double time) { return max_speed(time) / min_spacing_; }, t, t_end, cfl_,
                          velocity_.steady);
  };
  core::StepPlan plan = segment_.begin(t_, t_end, [&] { return velocity_.steady ? cfl_dt(t_) : 0.0; });
  // Particles that each move on their own, under step sizes that no particle decides (a steady or a uniform
  // field), take several steps in one pass: each block of particles takes them all while it is in L1. A pass
  // ends where on_step wants that step's state (SolverOptions::wants_state), at the end of the plan, or at
  // kPassParticleSteps; every other run steps one step a pass.
  const bool passes = local_rk_ && (velocity_.steady || velocity_.uniform);
  const std::size_t pass_limit =
      passes
          ? static_cast<std::size_t>(std::max(1L, kPassParticleSteps / std::max(1L, static_cast<long>(n_))))
          : 1;
  auto ends_pass = [&](double t_after, long steps_after) {
    return options_.on_step && (!options_.wants_state || options_.wants_state(t_after, steps_after));
  };
  std::vector<core::LocalStep> pass;
  while (!plan.done()) {
    pass.clear();
    do {
      const double t = plan.time();
      pass.push_back({t, plan.next(velocity_.steady ? 0.0 : cfl_dt(t))});
    } while (pass.size() < pass_limit && !plan.done() &&
             !ends_pass(plan.time(), steps_ + static_cast<long>(pass.size())));
    if (local_rk_) {  // kBlockParticles a block, wrapped there too
      const long positions = static_cast<long>(n_) * D;
      local_rk_->steps_local(
          std::span<double>(y_).first(positions), pass,  // ln J: rate 0, stays 0
          [this](double time, long lo, std::span<const double> y, std::span<double> dydt) {
            local_rates(time, lo, y, dydt);
          },
          kBlockParticles * D, parallel_velocity_ || velocity_.uniform,
          [this](long, std::span<double> y) { wrap_(y); },
          velocity_.uniform ? core::LocalRates::kSameEveryBlock : core::LocalRates::kState);
    } else {
      integrator_->step(y_, pass[0].t, pass[0].dt);
      wrap_positions();
    }
    const long first = steps_;
    steps_ += static_cast<long>(pass.size());
    for (std::size_t q = 0; q < pass.size(); ++q) segment_.step_taken();
    density_current_ = false;
    t_ = plan.time();
    if (continuity) {
      const std::span<const double> rho(y_.data() + n_ * (D + 1), n_);
      for (std::size_t i = 0; i < n_; ++i)
        if (!std::isfinite(rho[i]))
          throw core::NumericalError(steps_, t_, fmt::format("particle {}", i), "non-finite continuity density");
    }
    // The last pass's hooks see the density of t_end (its history row is the run's final mass).
    if (plan.done()) compute_output_density();
    // The hooks of each step of the pass, in order, with its time (the state is already the pass's last).
    for (std::size_t q = 0; q < pass.size(); ++q) {
      const double t_after = q + 1 < pass.size() ? pass[q + 1].t : t_;
      const long steps_after = first + static_cast<long>(q) + 1;
      if (options_.on_step) options_.on_step(t_after);
      if (options_.progress && steps_after % options_.progress_every == 0)
        options_.progress(t_after, steps_after);
    }
  }
  if (!density_current_) compute_output_density();
}

template <int D>
void SphSolver<D>::summation(const std::vector<Vec<D>>& x) {
  const double support_q = kernel_support(kernel_);
  if (!variable_h_) {
    // Kept between evaluations, so that its arrays are allocated once (the constructor checked support <= L/2).
    if (!cells_) cells_ = std::make_unique<CellList<D>>(box_, support_q * h0_);
    cells_->build(x);
    pairs_ += static_cast<double>(summation_density<D>(kernel_, *cells_, m_, std::span<const double>(&h0_, 1), rho_));
  } else {
    // Each particle searches 1.25 supports of its own h plus the skin (a list radius per particle): the few
    // particles of large h at the corners of an inflow reservoir no longer set every particle's search
    // volume.
    const double skin = kSkinFraction * support_q * h0_;
    search_reach_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) search_reach_[i] = 1.25 * support_q * h_[i];
    if (!list_) list_ = std::make_unique<NeighbourList<D>>(box_, 1.25 * support_q * h0_ + skin);
    for (int attempt = 0;; ++attempt) {
      in_neighbour_search(steps_, t_, [&] { list_->update(x, search_reach_, skin); });
      const VariableHResult r =
          variable_h_summation<D>(kernel_, *list_, search_reach_, x, m_, eta_, h_tolerance_, 100, h_, rho_);
      pairs_ += static_cast<double>(r.pairs);
      if (!r.needs_reach && r.converged) break;
      if (attempt == 20 || (!r.needs_reach && !r.converged))
        throw core::NumericalError(
            steps_, t_, "variable-h iteration",
            fmt::format("h = eta (m/rho)^(1/D) did not converge to {:g}", h_tolerance_));
    }
  }
  if (dehnen_aly_)
    dehnen_aly_correction<D>(kernel_, variable_h_ ? eta_ : h0_ / dx_, m_,
                             variable_h_ ? std::span<const double>(h_) : std::span<const double>(&h0_, 1), rho_);
}

template <int D>
void SphSolver<D>::compute_output_density() {
  std::vector<Vec<D>>& x = x_scratch_;  // rhs() fills it again before it reads it
  unpack_positions(y_, x);
  const auto start = Clock::now();
  if (method_ == DensityMethod::kSummation) {
    // The variable-h iteration starts from each h carried by its particle's volume change since the last
    // summation (from the h of that summation, every particle of a spreading flow outgrew its search reach).
    if (variable_h_ && !density_current_ && !ln_j_at_density_.empty())
      for (std::size_t i = 0; i < n_; ++i) h_[i] = smoothing_length_now(i);
    summation(x);
  } else {
    const std::span<const double> rho(y_.data() + n_ * (D + 1), n_);
    rho_.assign(rho.begin(), rho.end());
    if (variable_h_)
      for (std::size_t i = 0; i < n_; ++i) h_[i] = eta_ * std::pow(m_[i] / rho_[i], 1.0 / D);
  }
  rho_out_ = rho_;
  if (shepard_) {
    const std::span<const double> h = variable_h_ ? std::span<const double>(h_) : std::span<const double>(&h0_, 1);
    in_neighbour_search(steps_, t_, [&] {
      CellList<D> cells(box_, kernel_support(kernel_) * *std::max_element(h.begin(), h.end()));
      cells.build(x);
      pairs_ += static_cast<double>(shepard_filter<D>(kernel_, cells, m_, h, rho_, rho_out_));
    });
  }
  pair_seconds_ += seconds_since(start);
  if (variable_h_)
    ln_j_at_density_.assign(y_.begin() + static_cast<long>(n_ * D),
                            y_.begin() + static_cast<long>(n_ * (D + 1)));
  density_current_ = true;
  check_finite();
}

template <int D>
void SphSolver<D>::check_finite() const {
  for (std::size_t i = 0; i < n_; ++i) {
    if (std::isfinite(rho_out_[i])) continue;
    std::string where = fmt::format("particle {} at x = (", i);
    for (int a = 0; a < D; ++a) where += fmt::format("{}{:.6g}", a ? ", " : "", y_[i * D + a]);
    throw core::NumericalError(steps_, t_, where + ")", "non-finite density");
  }
}

template <int D>
std::vector<char> SphSolver<D>::inside_mask() const {
  std::vector<char> in(n_);
  for (std::size_t i = 0; i < n_; ++i) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = y_[i * D + a];
    in[i] = inside(box_, x) ? 1 : 0;
  }
  return in;
}

template <int D>
double SphSolver<D>::mass() const {
  // On a periodic box every particle's kernel lies in the box: the mass is sum m_j. With open sides it is the
  // interpolant's integral over the box, sum m_j phi_j with phi_j the part of kernel j inside
  // (sph/kernel_box_fraction.hpp, to about 1e-11): the integral that the projection on the cells approximates
  // (to its tensor rule's error, 1.3e-6 of M on expansion_3d), at a small part of its cost (a 3D projection
  // took about 0.4 s a history row at 32^3 particles; cell_averages still projects for the errors and
  // fields).
  if (box_.all_periodic()) return particle_mass();
  constexpr double kNoFace = std::numeric_limits<double>::infinity();
  std::vector<double> part(n_, 0.0);
  const long n = static_cast<long>(n_);
#pragma omp parallel for schedule(dynamic, 256) if (worth_threads(n))
  for (long j = 0; j < n; ++j) {
    if (m_[j] == 0) continue;
    const double h = smoothing_length_now(static_cast<std::size_t>(j));
    std::array<std::array<double, 2>, D> distance;
    bool finite = std::isfinite(h) && h > 0;
    for (int a = 0; a < D; ++a) {
      const double x = y_[j * D + a];
      finite = finite && std::isfinite(x);
      distance[a] = box_.periodic(a) ? std::array<double, 2>{kNoFace, kNoFace}
                                     : std::array<double, 2>{(x - box_.lo[a]) / h, (box_.hi[a] - x) / h};
    }
    part[j] = finite ? m_[j] * box_fraction_(distance) : std::numeric_limits<double>::quiet_NaN();
  }
  const double m = core::neumaier_sum(part);
  if (!std::isfinite(m))
    throw std::invalid_argument(
        "SPH mass: a particle has a non-finite position or a smoothing length not positive "
        "and finite");
  return m;
}

template <int D>
double SphSolver<D>::smoothing_length_now(std::size_t j) const {
  if (!variable_h_) return h0_;
  if (density_current_) return h_[j];
  if (method_ != DensityMethod::kSummation) return eta_ * std::pow(m_[j] / y_[n_ * (D + 1) + j], 1.0 / D);
  // rho_j J_j is constant along the trajectory (the continuity equation), so h = eta (m / rho)^(1/D) follows
  // J_j^(1/D) from its value at the last summation.
  return h_[j] * std::exp((y_[n_ * D + j] - ln_j_at_density_[j]) / D);
}

template <int D>
double SphSolver<D>::particle_mass() const {
  if (all_inside_) return particle_mass0_;
  const auto in = inside_mask();
  core::NeumaierSum s;
  for (std::size_t i = 0; i < n_; ++i)
    if (in[i]) s.add(m_[i]);
  return s.value();
}

template <int D>
double SphSolver<D>::total_mass() const {
  return core::neumaier_sum(m_);
}

template <int D>
double SphSolver<D>::volume_consistency() const {
  // Over the particles that carry mass: their volume estimate m_j / rho_j against the exact volume they stand
  // for, V0 J_j. Empty particles (rho0 = 0 on their lattice cell) estimate no volume, and dividing by |Omega|
  // counted their region as a deficit (-0.49 on square_1d).
  const auto in = inside_mask();
  core::NeumaierSum s, v;
  for (std::size_t i = 0; i < n_; ++i)
    if (in[i] && m_[i] > 0 && rho_out_[i] > 0) {
      s.add(m_[i] / rho_out_[i]);
      v.add(cell_volume_ * std::exp(y_[n_ * D + i]));
    }
  return v.value() > 0 ? (s.value() - v.value()) / v.value() : 0.0;
}

template <int D>
std::vector<double> SphSolver<D>::exact_density() const {
  std::vector<double> e(n_);
  for (std::size_t i = 0; i < n_; ++i) e[i] = rho0_x0_[i] * std::exp(-y_[n_ * D + i]);
  return e;
}

template <int D>
std::vector<double> SphSolver<D>::material_volumes() const {
  std::vector<double> v(n_);
  for (std::size_t i = 0; i < n_; ++i) v[i] = cell_volume_ * std::exp(y_[n_ * D + i]);
  return v;
}

template <int D>
core::Samples<D> SphSolver<D>::samples() const {
  const auto in = inside_mask();
  core::Samples<D> s;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!in[i]) continue;
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = y_[i * D + a];
    s.positions.push_back(x);
    s.values.push_back(rho_out_[i]);
    s.volumes.push_back(cell_volume_ * std::exp(y_[n_ * D + i]));  // V0 J_j: positive where rho_j is 0 too
  }
  return s;
}

template <int D>
std::vector<double> SphSolver<D>::cell_averages(const core::Grid<D>& grid) const {
  const auto x = positions();
  const std::span<const double> h = variable_h_ ? std::span<const double>(h_) : std::span<const double>(&h0_, 1);
  return project_to_grid<D>(kernel_, box_, grid, x, m_, h);
}

#define MASSLAB_INSTANTIATE(D)                                                                             \
  template class SphSolver<D>;                                                                            \
  template std::unique_ptr<core::Solver<D>> SphMethod::make<D>(const core::Case<D>&, const core::SolverOptions&); \
  template void SphMethod::validate<D>(const core::Case<D>&);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE
}  // namespace masslab::sph
