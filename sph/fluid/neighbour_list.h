// Verlet neighbour lists for moving particles (issue 6, item 3): a cell list with cells of edge
// >= r_list / 2, r_list = support + skin, bins the particles, and each row keeps every particle within
// r_list. A list stays valid while  support_now + 2 max_a |x_a - x_a(build)| < r_list, so it is
// rebuilt only when the particles have moved by half the skin (skin 0: rebuilt every step, the
// plain cell-list search). Rows are compressed (CSR), include the particle itself, and are filled
// in a fixed order (stencil cells lexicographic, particles by index within a cell), so a run is
// bitwise independent of the thread count. Built in parallel, two passes (count, fill), no atomics.
//
// Periodic axes use the minimum image: cells tile the periodic length exactly, positions are
// wrapped into the box at each build, and pair vectors are corrected by +-L (valid between builds
// because particles move by less than the skin).
//
// Also: the Morton (Z-order) permutation of a particle range, used to reorder the particles along
// a space-filling curve every few builds so that neighbours are close in memory.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "sph/neighbour_search.h"

namespace sphfem::io {
class StateArchive;
}

namespace sphfem::sph::fluid {

/// Axis-aligned box with optional periodicity per axis (minimum-image convention).
template <int dim>
struct PeriodicBox {
  using Point = Eigen::Matrix<double, dim, 1>;
  std::array<bool, dim> periodic{};
  Point lower = Point::Zero();   ///< lower corner [m]
  Point length = Point::Zero();  ///< edge lengths [m] (used on periodic axes)

  bool any() const
  {
    for (int d = 0; d < dim; ++d)
      if (periodic[d]) return true;
    return false;
  }
  /// Maps x into [lower, lower + length) on periodic axes; returns the shift added to x.
  Point wrap(Point& x) const
  {
    Point shift = Point::Zero();
    for (int d = 0; d < dim; ++d)
      if (periodic[d]) {
        const double before = x[d];
        x[d] -= length[d] * std::floor((x[d] - lower[d]) / length[d]);
        if (x[d] >= lower[d] + length[d]) x[d] -= length[d];  // rounding at the upper edge
        if (x[d] < lower[d]) x[d] += length[d];
        shift[d] = x[d] - before;
      }
    return shift;
  }
  /// Minimum image of a pair vector whose components lie within (-1.5 L, 1.5 L).
  void minimum_image(Point& dx) const
  {
    for (int d = 0; d < dim; ++d)
      if (periodic[d]) {
        if (dx[d] > 0.5 * length[d])
          dx[d] -= length[d];
        else if (dx[d] < -0.5 * length[d])
          dx[d] += length[d];
      }
  }
};

/// What the rows of rigid boundary particles (a >= n_partners) hold.
enum class BoundaryRows {
  all_neighbours,  ///< every particle within r_list (boundary particles that need their boundary
                   ///< neighbours too: the corrected velocity gradient of a viscous wall)
  partners_only,   ///< only the partners b < n_partners (fluid) within r_list, in the same order:
                   ///< the boundary-boundary part of a static wall does not change between builds
};

template <int dim>
class NeighbourList {
 public:
  using Point = Eigen::Matrix<double, dim, 1>;

  /// Rebuilds the rows for radius r_list. Rows of particles a >= n_partners (rigid boundary
  /// particles) are kept only when they hold at least one partner b < n_partners (a fluid
  /// particle), and are left empty otherwise; pass n_partners = x.size() to keep every row.
  /// `boundary` says whether a kept boundary row lists its boundary neighbours too.
  /// Periodic positions must already be wrapped into the box. Throws std::runtime_error when a
  /// periodic length is below 2 r_list (minimum image ambiguous).
  void build(const std::vector<Point>& x, double r_list, const PeriodicBox<dim>& box, std::size_t n_partners,
             BoundaryRows boundary = BoundaryRows::all_neighbours);

  // The list's state: the rows are a deterministic function of the positions they were built from,
  // (radius, box, n_partners, boundary), so a restart that saves the build positions (the solver's
  // x_build) and these values rebuilds the same rows bit for bit; builds() is a counter only.
  const NeighbourRows& rows() const { return rows_; }
  double radius() const { return radius_; }
  std::size_t builds() const { return builds_; }
  std::size_t n_partners() const { return n_partners_; }
  BoundaryRows boundary_rows() const { return boundary_; }
  std::size_t bytes() const;
  /// Saves or restores the rows, radius and build count (fluid_checkpoint.cpp); the work arrays are
  /// refilled by the next build.
  void checkpoint(io::StateArchive& ar);

 private:
  /// The cell grid of one build: cells of edge >= r_list / 2, periodic axes tiled exactly.
  struct Grid {
    Point lo, cell;
    std::array<std::int64_t, dim> ncell{}, stride{};
    std::int64_t total = 0;
    std::array<std::int64_t, dim> cell_of(const Point& p) const;
    std::int64_t flat(const std::array<std::int64_t, dim>& c) const;
  };
  // The named steps of build().
  void make_grid(const std::vector<Point>& x, const PeriodicBox<dim>& box);
  void bin_particles(const std::vector<Point>& x);
  void mark_cells_near_partners(const PeriodicBox<dim>& box);
  std::vector<std::size_t> split_by_work(int threads, std::size_t& work_total) const;
  void reserve_buffers(int threads, std::size_t last_entries, std::size_t work_total);
  void fill_row(std::size_t i, const std::vector<Point>& x, const PeriodicBox<dim>& box,
                std::vector<std::int32_t>& buf) const;
  void fill_rows(const std::vector<Point>& x, const PeriodicBox<dim>& box, int threads,
                 const std::vector<std::size_t>& split, std::size_t work_total);

  NeighbourRows rows_;
  double radius_ = 0.0;
  std::size_t builds_ = 0;
  std::size_t n_partners_ = 0;
  BoundaryRows boundary_ = BoundaryRows::all_neighbours;
  Grid grid_;
  // Persistent work arrays (no allocation once their capacity is reached).
  std::vector<std::int64_t> cell_start_, fill_;
  std::vector<std::int64_t> partner_end_;  ///< per cell: end of its partners in sorted_ (partners_only)
  std::vector<std::int64_t> point_cell_;
  std::vector<std::int32_t> sorted_;
  std::vector<double> xs_;                           ///< positions in cell order
  std::vector<std::uint8_t> near_, near_tmp_;        ///< cell has a partner within its stencil
  std::vector<std::vector<std::int32_t>> buffers_;  ///< one per thread
};

/// The permutation (new index -> old index) of particles [begin, end) sorted along the Morton
/// curve of a grid of edge `cell`; indices outside the range map to themselves. Ties keep the
/// index order, so the permutation is deterministic.
template <int dim>
std::vector<std::int32_t> morton_order(const std::vector<Eigen::Matrix<double, dim, 1>>& x, std::size_t begin,
                                       std::size_t end, double cell);

/// All pairs within `radius` under the minimum image (O(N^2)), for tests; rows sorted.
template <int dim>
NeighbourRows brute_force_neighbours(const std::vector<Eigen::Matrix<double, dim, 1>>& x, double radius,
                                     const PeriodicBox<dim>& box);

}  // namespace sphfem::sph::fluid
