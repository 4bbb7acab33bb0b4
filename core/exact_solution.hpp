// Exact density of rho_t + div(rho u) = 0 for a prescribed u (DESIGN.md section 3):
//   rho(x, t) = rho0(X) * exp(-integral_0^t div u(X(s), s) ds),  X the foot at t = 0 of the characteristic through x.
// Closed form where the velocity field offers one; otherwise the characteristics (and the divergence integral)
// are traced backwards in batches by CharacteristicTracer. Exact cell averages in 1D on a periodic line need no
// divergence at all: the mass of a cell at t is the mass of rho0 between the feet of its faces,
//   avg_i(t) = (1/dx) integral_{X(x_{i-1/2})}^{X(x_{i+1/2})} rho0(xi) d xi.
// Cheap cases first: a separable rho0 (core/separable.hpp) under a characteristic that maps each axis on its own
// (uniform translation, the linear field) is averaged by one-dimensional rows; at a time where the closed form
// returns every point home (whole periods of a translation, rotation, swirl or deformation) the averages are those
// of t = 0, computed once per grid and kept.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/box.hpp"
#include "core/characteristics.hpp"
#include "core/grid.hpp"
#include "core/profile.hpp"
#include "core/quadrature.hpp"
#include "core/separable.hpp"
#include "core/velocity.hpp"

namespace masslab::core {

template <int D>
class ExactSolution {
 public:
  enum class Path { kClosedFormIfKnown, kCharacteristics };
  ExactSolution(Box<D> box, Profile<D> rho0, VelocityField<D> u, Path path = Path::kClosedFormIfKnown);

  double operator()(const Vec<D>& x, double t) const;
  // Foot X of the characteristic and the factor exp(-int div u), by the chosen path.
  std::pair<Vec<D>, double> characteristic(const Vec<D>& x, double t) const;
  // Exact averages over the interior cells of `grid` at time t, by the rule `spec` names.
  std::vector<double> cell_averages(const Grid<D>& grid, double t, const QuadratureSpec& spec) const;
  // The same averages by `points` Gauss-Legendre points per axis where rho(., t) is separable (a separable
  // rho0 under a uniform or linear field: one-dimensional rows), nullopt otherwise; inflow ghosts take them.
  std::optional<std::vector<double>> separable_averages(const Grid<D>& grid, double t, int points) const;
  // Traces a probe lattice of the box back from t_end; a field that cannot be traced (non-finite, singular,
  // too stiff for the step budget) throws TraceError within seconds, before any run starts.
  void check_traceable(double t_end) const;
  bool closed_form() const { return use_closed_form_; }
  // Whether cell_averages at t traces a characteristic back from every quadrature node (2D and 3D, no closed
  // form at t): an ODE solve a node, minutes on a 48^3 grid.
  bool traced_at(double t) const;
  const Profile<D>& initial() const { return rho0_; }

 private:
  std::vector<double> face_preimage_averages(const Grid<D>& grid, double t, const QuadratureSpec& spec) const;
  // The averages of rho0, computed once per grid and rule (the last one asked for is kept).
  std::vector<double> initial_averages(const Grid<D>& grid, const QuadratureSpec& spec) const;
  // Whether the closed form at t maps a probe lattice of the box onto itself (to 1e-15 of the box) with factor 1:
  // the catalogue's closed forms are affine maps, or the identity at whole periods, so the lattice decides.
  bool returns_home(double t) const;
  // rho(., t) as a separable form, where rho0 is separable and the closed form maps each axis on its own.
  std::optional<SeparableForm<D>> separable_at(double t) const;
  Box<D> box_;
  Profile<D> rho0_;
  VelocityField<D> u_;
  bool use_closed_form_;
  struct InitialCache {
    std::mutex mutex;
    Vec<D> lo, hi;
    Index<D> cells{}, first{};
    int points = 0;
    bool adaptive = false, error_controlled = false;
    double tolerance = 0;
    std::vector<double> averages;
  };
  std::shared_ptr<InitialCache> cache_ = std::make_shared<InitialCache>();
};

extern template class ExactSolution<1>;
extern template class ExactSolution<2>;
extern template class ExactSolution<3>;

}  // namespace masslab::core
