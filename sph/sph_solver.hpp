// The SPH particle solver for rho_t + div(rho u) = 0 with u(x, t) prescribed: particles of fixed mass move with
// dx_j/dt = u(x_j, t) (native Runge-Kutta or ARKODE), carry ln J_j with d ln J/dt = div u so that the exact density
// along the trajectory is rho0(x_j(0)) / J_j, and their density is the summation (Monaghan 1992, ARAA 30:543) or
// continuity estimate (Price 2012, JCP 231:759). The solver surface of DESIGN.md section 3.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/case.hpp"
#include "core/grid.hpp"
#include "core/samples.hpp"
#include "core/segment_plan.hpp"
#include "core/solver.hpp"
#include "core/time_integrator.hpp"
#include "sph/kernel.hpp"
#include "sph/kernel_box_fraction.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"
#include "sph/periodic_wrap.hpp"
#include "sph/sph_settings.hpp"

namespace masslab::sph {

struct SphRunOptions {
  std::optional<int> resolution;  // particles per axis, overriding sph.particles (the projection grid follows)
  std::function<void(double t, long steps)> progress;  // called about every progress_every steps
  std::function<void(double t)> on_step;               // called after every step
  std::function<bool(double t, long steps)> wants_state;  // core::SolverOptions::wants_state
  long progress_every = 200;
};

// Verlet-list skin as a fraction of the kernel support: lists are rebuilt once a particle has moved half of it.
inline constexpr double kSkinFraction = 0.2;

template <int D>
class SphSolver final : public core::Solver<D> {
 public:
  // Validates the case's sph settings (kernel, density, integrator names; Dehnen-Aly only with Wendland kernels in
  // 3D and summation density; the support against the periodic lengths) and throws InputError naming the file,
  // key and value. Particles start on the sph.particles lattice (cell centres, optional jitter), masses are exact
  // cell integrals of rho0, h = h_over_dx * dx with dx the geometric mean lattice spacing. Continuity densities
  // start from the exact rho0(x_j). Open sides (not walls) get a reservoir of lattice layers outside the box, 1.5
  // supports deep plus the inflow until t_end; only particles inside the box count for mass, samples and norms.
  // Walls get no image particles: the density next to a wall has the one-sided deficiency of an open boundary.
  explicit SphSolver(const core::Case<D>& c, SphRunOptions options = {});
  ~SphSolver() override;
  SphSolver(const SphSolver&) = delete;
  SphSolver& operator=(const SphSolver&) = delete;

  void advance_to(double t) override;
  double time() const override { return t_; }
  long steps() const override { return steps_; }
  long stage_evaluations() const override { return evaluations_offset_ + integrator_->rhs_evaluations(); }

  // The mass of the SPH interpolant on grid() (DESIGN.md section 7: sum m_j is exact by construction, so the
  // drift is measured on a grid projection); on a periodic box that projection hands out exactly sum m_j, which
  // is returned without projecting.
  double mass() const override;
  // Neumaier sum of m_j over the particles inside the box: with no open axis, constant to the last bit.
  double particle_mass() const;
  // Particle mass that has left the box (open domains).
  double outflow() const override { return particle_mass0_ - particle_mass(); }
  bool history_reads_state() const override { return !all_inside_; }
  // All particles, reservoir included: constant to the last bit on every case.
  double total_mass() const;
  // Particles inside the box: positions (wrapped), density, and the material volume V0 J_j each stands for (the
  // weights of the particle norms; m_j / rho_j would be undefined where rho_j = 0).
  core::Samples<D> samples() const override;
  core::SampleKind sample_kind() const override { return core::SampleKind::kPointValues; }
  // The exact density along each trajectory, rho0(x_j(0)) / J_j, of the particles inside the box.
  std::vector<double> exact_at_samples() const override;
  // The SPH interpolant sum_j m_j W(x - x_j, h_j) averaged over the cells of `grid` (project_to_grid).
  std::vector<double> cell_averages(const core::Grid<D>& grid) const override;
  // The projection grid of the case (sph.grid cells over the box).
  const core::Grid<D>& grid() const override { return grid_; }
  std::string settings() const override { return sph_settings_line(sph_); }
  const SphSettings& sph_settings() const { return sph_; }
  double work() const override { return static_cast<double>(n_) * stage_evaluations(); }
  std::string work_unit() const override { return "particle-stage updates"; }
  // particles, volume_consistency, particle_mass_drift (sum m_j inside the box, relative; with open sides all
  // particles, reservoir included: 0 to the last bit), pair_interactions_per_s.
  std::vector<core::SolverExtra> extras() const override;
  // Positions, ln J and continuity densities, smoothing lengths, output densities, time, steps, right-hand-side
  // evaluations, pair counts and the step plan in progress.
  void save_state(std::ostream& out) const override;
  void load_state(std::istream& in) override;

  // All particles (reservoir included), in particle order.
  std::size_t particle_count() const { return m_.size(); }
  std::vector<Vec<D>> positions() const;
  std::span<const double> density() const { return rho_out_; }  // after the Shepard filter when asked for
  std::span<const double> masses() const { return m_; }
  std::span<const double> smoothing_lengths() const { return h_; }
  std::vector<double> exact_density() const;  // rho0(x_j(0)) / J_j
  // The exact volume of each particle's lattice cell carried by the flow, V0 J_j (positive where rho is 0 too).
  std::vector<double> material_volumes() const;
  std::vector<char> inside_mask() const;      // 1 for the particles inside the box
  // (sum m_j / rho_j - sum V0 J_j) / sum V0 J_j over the particles inside that carry mass: SPH's volume estimate
  // against the exact volume those particles stand for (on a full periodic lattice, |Omega|). Empty particles are
  // left out (they estimate no volume); steep tails, where m_j / rho_j is ill-conditioned, still read below 0.
  double volume_consistency() const;

  KernelKind kernel() const { return kernel_; }
  DensityMethod method() const { return method_; }
  double spacing() const { return dx_; }
  double smoothing_length() const { return h0_; }
  // Pair interactions evaluated (pairs i != j inside the support) and the seconds spent in density pair loops
  // including their neighbour searches.
  double pair_interactions() const { return pairs_; }
  double pair_seconds() const { return pair_seconds_; }
  long neighbour_builds() const;

 private:
  void rhs(double t, std::span<const double> y, std::span<double> dydt);
  void unpack_positions(std::span<const double> y, std::vector<Vec<D>>& x) const;
  void velocities(const std::vector<Vec<D>>& x, double t);
  void compute_output_density();
  void summation(const std::vector<Vec<D>>& x);
  void wrap_positions();
  void check_finite() const;
  double max_speed(double t);
  // Particle j's smoothing length at the state's time: h_j where the density is current; between density
  // evaluations (a mass-history row) with variable h, eta (m_j / rho_j)^(1/D) of the continuity density, or
  // for summation density h_j carried by the particle's volume change since the last evaluation.
  double smoothing_length_now(std::size_t j) const;

  core::CaseSource source_;  // where each setting was written, for errors after construction
  SphSettings sph_;
  core::Box<D> box_;
  PeriodicWrap<D> wrap_;  // box_'s wrap of whole particles
  core::VelocityField<D> velocity_;
  core::Grid<D> grid_;
  SphRunOptions options_;
  KernelKind kernel_ = KernelKind::kCubic;
  KernelBoxFraction<D> box_fraction_{KernelKind::kCubic};  // of kernel_: the interpolant's mass in the box
  DensityMethod method_ = DensityMethod::kSummation;
  bool variable_h_ = false, shepard_ = false, dehnen_aly_ = false, parallel_velocity_ = true, divergence_free_ = false;
  double eta_ = 0, h_tolerance_ = 1e-10, cfl_ = 0.4, dx_ = 0, h0_ = 0, min_spacing_ = 0, cell_volume_ = 0;
  std::size_t n_ = 0;
  std::vector<double> m_, h_, rho_, rho_out_, rho0_x0_;
  std::vector<double> y_;  // positions (N D), ln J (N), then rho (N) for continuity densities
  std::vector<Vec<D>> x_scratch_, u_scratch_;
  // A separable field's u(x, 0) at the particles after shape_steps_ steps (max_speed; -1: none yet), also the
  // first stage's rates of the step from there (local_rates).
  std::vector<Vec<D>> shape_;
  long shape_steps_ = -1;
  std::vector<double> h_scratch_;
  std::vector<double> ln_j_at_density_;  // variable h: each particle's ln J at the last density evaluation
  std::vector<double> search_reach_;  // variable-h summation: each particle's list reach (summation())
  std::unique_ptr<NeighbourList<D>> list_;
  std::unique_ptr<CellList<D>> cells_;  // summation density with a fixed h
  std::unique_ptr<core::TimeIntegrator> integrator_;
  // Summation density under a volume-keeping field: each particle follows its own ODE, and the native
  // Runge-Kutta steps block by block, several steps a pass (steps_local); null otherwise.
  core::ExplicitRungeKutta* local_rk_ = nullptr;
  // dx/dt = u of the positions y, unknowns [lo, lo + y.size()) of the state.
  void local_rates(double t, long lo, std::span<const double> y, std::span<double> dydt) const;
  // At most about this many particle-steps in one steps_local pass (about 0.2 s: Ctrl-C stays prompt).
  static constexpr long kPassParticleSteps = 1L << 26;
  static constexpr long kBlockParticles = 64;  // steps_local's block: its stages and steps stay in L1
  double t_ = 0, pairs_ = 0, pair_seconds_ = 0, particle_mass0_ = 0, total_mass0_ = 0;
  bool all_inside_ = false;  // all-periodic box: particle_mass() is particle_mass0_ (set after it is taken)
  long steps_ = 0;
  long evaluations_offset_ = 0;  // right-hand-side evaluations before a restart
  core::SegmentPlan segment_;
  // rho_out_ belongs to the current positions (false between the steps of an advance_to; a checkpoint taken at
  // its last step is restarted with the output densities still to compute).
  bool density_current_ = true;
};

extern template class SphSolver<1>;
extern template class SphSolver<2>;
extern template class SphSolver<3>;

// The registry's entry for SPH (compare/solver_registry.cpp): resolution = particles per axis, and the
// projection grid follows; validate checks the kernel, density and integrator names.
struct SphMethod {
  static constexpr const char* kName = "sph";
  static constexpr const char* kSummary = "smoothed particle hydrodynamics: mass on particles, spread by a kernel";
  static constexpr const char* kSchemeKey = "sph.kernel";
  static constexpr const char* kIntegratorKey = "sph.integrator";
  static std::vector<std::string> scheme_names() {
    std::vector<std::string> names;
    for (KernelKind k : kAllKernels) names.push_back(kernel_name(k));
    return names;
  }
  template <int D>
  static std::unique_ptr<core::Solver<D>> make(const core::Case<D>& c, const core::SolverOptions& o);
  template <int D>
  static void validate(const core::Case<D>& c);
};

}  // namespace masslab::sph
