// The weak-form right-hand side d(rho_bar_i)/dt = -(1/V_i) sum_faces F_f A_f on a uniform grid (DESIGN.md
// section 1), in one pass per evaluation: each block of x-rows walks its rows and computes the x faces of a
// row, the y faces above it (a row of x-contiguous faces) and the z faces above it, keeping the faces below
// from the previous row or plane. Each face flux is computed once (once more at block edges), the field is
// read once from memory, and the caller receives L row by row while it is in cache (RowSink): FusedRungeKutta
// forms the next stage there. OpenMP over blocks, one parallel region per evaluation, no allocation per call.
// Its parts, each in its own file: the face velocities (fv/face_velocities.hpp; axes with zero velocity are
// skipped, a uniform velocity is a number), the ghost cells (fv/ghost_fill.hpp; outflow extrapolation of the
// scheme's degree), the row layout and the sparse row mask (fv/row_layout.hpp): sparse mode skips rows whose
// cells and stencil neighbours are all exactly zero (bit-identical to the dense sweep).
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "core/box.hpp"
#include "core/decomposition.hpp"
#include "core/function_ref.hpp"
#include "core/grid.hpp"
#include "core/velocity.hpp"
#include "fv/face_velocities.hpp"
#include "fv/fork_choice.hpp"
#include "fv/ghost_fill.hpp"
#include "fv/halo_exchange.hpp"
#include "fv/row_layout.hpp"
#include "fv/scheme.hpp"

namespace masslab::fv {

struct SweepCounters {
  std::array<long, 3> face_rows{};     // face rows computed per axis
  std::array<long, 3> skipped_rows{};  // face rows skipped as exactly zero (sparse mode)
  std::array<long, 3> faces{};         // face fluxes computed per axis (sparse mode: the parts of rows that may
                                       // be nonzero)
  long forked_stages = 0, serial_stages = 0;  // stages swept by a team of threads, by this thread alone
};

template <int D>
class FluxDivergence {
 public:
  // Cell average of the inflow density over the cell [lo, hi] at time t.
  using InflowData = CellInflow<D>;

  // A distributed run passes its decomposition (outliving this), grid being its block: ghosts shared with
  // other ranks come from a halo exchange before each sweep, and the time step and the active axes are
  // reduced over the ranks.
  FluxDivergence(const core::Grid<D>& grid, const core::Box<D>& box, const core::VelocityField<D>& velocity,
                 const SchemeInfo& scheme, InflowData inflow, bool sparse = false,
                 const core::Decomposition<D>* decomposition = nullptr);
  FluxDivergence(const FluxDivergence&) = delete;  // holds a pointer into its own scratch block, and its
                                                   // parts references to each other
  FluxDivergence& operator=(const FluxDivergence&) = delete;

  // Receives the values of L = -div_h F on cells x0 .. x0 + n - 1 of interior x-row r (rows numbered over y,
  // then z), or nullptr where every face flux touching them is exactly zero (sparse mode); called once per row
  // or row segment, from the thread that made it. Rows are whole (x0 = 0, n = nx) except a long 1D row, which
  // is cut into segments of about kSegmentCells (a split fixed by the grid, so any thread count gives the same
  // bits; sparse mode is off there, its mask being one flag per row).
  using RowSink = core::FunctionRef<void(long r, int x0, int n, const double* L)>;
  static constexpr int kSegmentCells = 16384;

  // dydt = -div_h(F(y)) at time t; y and dydt hold the interior cells, x fastest. If dydt has one entry more,
  // it receives the net outflow rate through the domain boundary, sum over boundary faces of F A (outward),
  // so that the time integral B of that entry keeps mass + B constant to round-off on open domains as well.
  void operator()(double t, std::span<const double> y, std::span<double> dydt);

  // The same operator on a field q stored with the ghost layer of grid() (interior written by the caller; the
  // ghosts are filled here). row_nonzero (sparse mode, else nullptr): one flag per padded x-row of q,
  // flag_count() of them, 0 meaning every value of the row is exactly zero; the caller keeps the flags of the
  // interior rows (row_flag(r)), the ghost rows are kept here. Returns the net outflow rate.
  double sweep(double t, double* q, unsigned char* row_nonzero, RowSink emit);

  // Face values |q_f| below `value` (an absolute density) give a zero flux: F = u q_f is set to 0 where
  // |F| < value |u|. 0 (the default) computes every flux as it is.
  void set_zero_below(double value) { zero_below_ = value; }
  // Inflow data of a whole side's ghosts in one call where the source offers it (GhostFill::set_slab_inflow).
  void set_slab_inflow(SlabInflow<D> slab) { ghosts_.set_slab_inflow(std::move(slab)); }

  // sum over axes of max |u . n| / dx at time t (over all ranks): the CFL number is dt times this.
  double signal_rate(double t);
  bool axis_active(int axis) const { return faces_.active(axis); }
  bool sparse() const { return sparse_; }
  const core::Grid<D>& grid() const { return grid_; }  // with the ghost layer: the storage layout of sweep()
  long rows() const { return layout_.rows(); }
  std::ptrdiff_t row_offset(long r) const { return layout_.offset(r); }  // first interior cell of row r
  std::size_t row_flag(long r) const { return layout_.flag(r); }
  std::size_t flag_count() const { return layout_.flag_count(); }
  const SweepCounters& counters() const { return counters_; }
  const HaloExchange<D>* halo() const { return halo_.get(); }

 private:
  void update_faces(double t);  // the face velocities at t, with the active axes of all ranks
  struct UnitTally {  // per block of rows, summed in block order: the same totals for any thread count
    std::array<double, 3> outflow{};
    std::array<long, 3> computed{}, skipped{}, faces{};
  };
  void sweep_unit(long unit, double* q, unsigned char* row_nonzero, RowSink emit, UnitTally& tally);
  struct RowScratch {  // a thread's face rows and row of L (sweep_unit)
    double *Fx, *Fy_lo, *Fy_hi, *L, *Fz_lo, *Fz_hi;
  };
  // The rows of block [y0, y1) x [z0, z1) where every face is computed: whole rows, no skipped rows, no flux
  // floor.
  void sweep_rows_dense(int y0, int y1, int z0, int z1, double* q, unsigned char* row_nonzero, RowSink emit,
                        UnitTally& tally, const RowScratch& s);

  core::Grid<D> grid_;  // with the scheme's ghost layer
  core::Box<D> box_;
  SchemeInfo scheme_;
  bool sparse_;
  RowLayout<D> layout_;
  FaceVelocities<D> faces_;
  GhostFill<D> ghosts_;    // reads grid_, box_, faces_ and layout_
  const core::Decomposition<D>* decomposition_ = nullptr;
  std::unique_ptr<HaloExchange<D>> halo_;  // distributed runs
  double reduced_time_;                   // the time of the last reduction of the active axes
  std::array<bool, 3> open_lo_{}, open_hi_{};  // sides on the box's open boundary (outflow tallies)
  bool x_periodic_ = false;  // periodic x within this block: a row's x ghosts are copies of its own ends
  bool x_inflow_ = false;    // an x side may take inflow data (filled before the sweep: GhostFill::fill_axis)
  double zero_below_ = 0;  // set_zero_below
  bool prefetch_ = false;  // the dense sweep prefetches rows ahead (core::worth_prefetching of a field array)
  ForkChoice fork_;        // whether a stage forks threads: never, always, or the faster in timed trials
  long units_ = 1;
  std::vector<int> x_bounds_;               // segment starts along x (1D only; else 0, nx)
  std::vector<int> y_bounds_, z_bounds_;    // block starts along y and z (units: y blocks fastest)
  std::vector<double> zeros_;               // a face row of zeros: where a face row is skipped (sparse mode)
  std::vector<double> q_;                   // ghosted copy of y for operator()
  std::vector<unsigned char> row_nonzero_;  // its row flags, sparse mode only
  std::vector<std::pair<int, int>> row_spans_;  // sparse mode, 2D and 3D: first and last nonzero x of each
                                               // padded row in this stage (lo > hi: none)
  bool spans_ = false;                         // row_spans_ made for this stage
  bool dense_faces_ = false;                   // every row flagged this stage: faces chosen as in dense mode
  std::array<bool, 3> unit_ghosts_{};          // y, z: each unit fills the ghost rows beside it this stage
  std::vector<double>
      scratch_;  // per thread: face rows and one row of L, scratch_stride_ apart from scratch_base_
  double* scratch_base_ = nullptr;
  std::size_t scratch_stride_ = 0;
  int scratch_threads_ = 0;
  std::vector<UnitTally> tallies_;
  // Distributed: the units whose stencils stay inside the block (swept while the halo is in flight) and those
  // that read exchanged ghosts (swept after it has arrived).
  std::vector<long> inner_units_, edge_units_;
  SweepCounters counters_;
};

extern template class FluxDivergence<1>;
extern template class FluxDivergence<2>;
extern template class FluxDivergence<3>;

}  // namespace masslab::fv
