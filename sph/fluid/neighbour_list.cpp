#include "sph/fluid/neighbour_list.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>
#include <omp.h>

namespace sphfem::sph::fluid {

namespace {

/// Cells of edge >= r_list / 2 (stencil of 5 per axis): in 3-D the stencil volume is 15.6 r^3
/// against 27 r^3 with cells of edge r_list, so 27 % instead of 16 % of the candidates are
/// neighbours (measured 2x faster builds on the dam_break_cylinder lattice).
constexpr int kCellsPerRadius = 2;
constexpr int kStencil = 2 * kCellsPerRadius + 1;

}  // namespace

template <int dim>
std::array<std::int64_t, dim> NeighbourList<dim>::Grid::cell_of(const Point& p) const
{
  std::array<std::int64_t, dim> c;
  for (int d = 0; d < dim; ++d)
    c[d] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((p[d] - lo[d]) / cell[d])), 0, ncell[d] - 1);
  return c;
}

template <int dim>
std::int64_t NeighbourList<dim>::Grid::flat(const std::array<std::int64_t, dim>& c) const
{
  std::int64_t f = 0;
  for (int d = dim - 1; d >= 0; --d) f = f * ncell[d] + c[d];
  return f;
}

template <int dim>
void NeighbourList<dim>::build(const std::vector<Point>& x, double r_list, const PeriodicBox<dim>& box,
                               std::size_t n_partners, BoundaryRows boundary)
{
  const std::size_t n = x.size();
  radius_ = r_list;
  n_partners_ = std::min(n_partners, n);
  boundary_ = boundary;
  ++builds_;
  rows_.offset.assign(n + 1, 0);
  if (n == 0) return;
  if (!(r_list > 0.0)) throw std::invalid_argument("NeighbourList: radius must be positive");

  make_grid(x, box);
  bin_particles(x);
  if (n_partners_ < n) mark_cells_near_partners(box);
  const int threads = omp_get_max_threads();
  std::size_t work_total = 0;  // rows to fill
  const std::vector<std::size_t> split = split_by_work(threads, work_total);
  fill_rows(x, box, threads, split, work_total);
}

/// Grid: periodic axes tile [lower, lower + L) exactly; other axes span the particles.
template <int dim>
void NeighbourList<dim>::make_grid(const std::vector<Point>& x, const PeriodicBox<dim>& box)
{
  const std::size_t n = x.size();
  const double r_list = radius_;
  const double edge = r_list / kCellsPerRadius;
  Grid& g = grid_;
  Point xmin = x[0], xmax = x[0];
  for (const auto& p : x) {
    xmin = xmin.cwiseMin(p);
    xmax = xmax.cwiseMax(p);
  }
  std::int64_t total = 1;
  for (int d = 0; d < dim; ++d) {
    if (box.periodic[d]) {
      if (!(box.length[d] > 2.0 * r_list))
        throw std::runtime_error(fmt::format("periodic length {} m along axis {} is below twice the neighbour "
                                             "radius {} m: enlarge the domain or reduce the smoothing length",
                                             box.length[d], d, r_list));
      g.lo[d] = box.lower[d];
      g.ncell[d] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(box.length[d] / edge)));
      g.cell[d] = box.length[d] / static_cast<double>(g.ncell[d]);
    } else {
      g.lo[d] = xmin[d];
      g.ncell[d] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor((xmax[d] - xmin[d]) / edge)) + 1);
      g.cell[d] = edge;
    }
    g.stride[d] = total;
    total *= g.ncell[d];
  }
  g.total = total;
  // As many cells as 8 per particle at edge r_list: beyond, the particles are spread far apart.
  std::int64_t cell_bound = 8 * static_cast<std::int64_t>(n) + 4096;
  for (int d = 0; d < dim; ++d) cell_bound *= kCellsPerRadius;
  if (total > cell_bound)
    throw std::runtime_error(fmt::format("neighbour list: {} cells for {} particles: the particles are spread far "
                                         "apart (a particle escaped?)",
                                         total, n));
}

/// Counting sort into cells (stable: particle index order within a cell, so partners come first),
/// and the positions in cell order, so that the candidates of a run of cells are contiguous in memory.
template <int dim>
void NeighbourList<dim>::bin_particles(const std::vector<Point>& x)
{
  const std::size_t n = x.size();
  const std::int64_t total = grid_.total;
  cell_start_.assign(total + 1, 0);
  point_cell_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    point_cell_[i] = grid_.flat(grid_.cell_of(x[i]));
    ++cell_start_[point_cell_[i] + 1];
  }
  for (std::int64_t c = 0; c < total; ++c) cell_start_[c + 1] += cell_start_[c];
  sorted_.resize(n);
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) sorted_[fill_[point_cell_[i]]++] = static_cast<std::int32_t>(i);

  xs_.resize(static_cast<std::size_t>(dim) * n);
#pragma omp parallel for schedule(static)
  for (std::size_t s = 0; s < n; ++s)
    for (int d = 0; d < dim; ++d) xs_[dim * s + d] = x[sorted_[s]][d];

  if (boundary_ == BoundaryRows::partners_only && n_partners_ < n) {
    partner_end_.resize(total);
    for (std::int64_t c = 0; c < total; ++c) {
      std::int64_t s = cell_start_[c];
      while (s < cell_start_[c + 1] && static_cast<std::size_t>(sorted_[s]) < n_partners_) ++s;
      partner_end_[c] = s;
    }
  }
}

/// A boundary row is kept only next to the partners: near_[c] says whether a stencil cell of c holds
/// a partner; the flag of the cells holding partners, dilated by the stencil one axis at a time.
template <int dim>
void NeighbourList<dim>::mark_cells_near_partners(const PeriodicBox<dim>& box)
{
  const std::int64_t total = grid_.total;
  near_.assign(total, 0);
  for (std::int64_t c = 0; c < total; ++c)
    near_[c] = cell_start_[c] < cell_start_[c + 1] && static_cast<std::size_t>(sorted_[cell_start_[c]]) < n_partners_;
  near_tmp_.resize(total);
  for (int d = 0; d < dim; ++d) {
    // Flat index = (o * ncell[d] + k) * stride[d] + in: OR of the rows k - K .. k + K along axis d.
    const std::int64_t inner = grid_.stride[d], len = grid_.ncell[d], outer = total / (inner * len);
    for (std::int64_t o = 0; o < outer; ++o)
      for (std::int64_t k = 0; k < len; ++k) {
        std::uint8_t* dst = near_tmp_.data() + (o * len + k) * inner;
        std::fill(dst, dst + inner, std::uint8_t{0});
        for (int off = -kCellsPerRadius; off <= kCellsPerRadius; ++off) {
          std::int64_t kk = k + off;
          if (box.periodic[d])
            kk = ((kk % len) + len) % len;
          else if (kk < 0 || kk >= len)
            continue;
          const std::uint8_t* src = near_.data() + (o * len + kk) * inner;
          for (std::int64_t in = 0; in < inner; ++in) dst[in] |= src[in];
        }
      }
    near_.swap(near_tmp_);
  }
}

/// Ranges of equal work, not of equal length: the fluid rows come first and boundary particles
/// away from the fluid cost nothing, so equal lengths left one thread with every fluid row (with
/// the static boundary pass in fluid_solver.cpp, the 3-D dam break ran at 57-75 % parallel
/// efficiency on 2 threads; 84-93 % with both fixed).
template <int dim>
std::vector<std::size_t> NeighbourList<dim>::split_by_work(int threads, std::size_t& work_total) const
{
  const std::size_t n = point_cell_.size();
  const bool any_boundary = n_partners_ < n;
  std::vector<std::size_t> split(threads + 1, n);
  split[0] = 0;
  auto busy = [&](std::size_t i) { return i < n_partners_ || !any_boundary || near_[point_cell_[i]]; };
  std::size_t& work = work_total;
  for (std::size_t i = 0; i < n; ++i) work += busy(i);
  std::size_t done = 0;
  int t = 1;
  for (std::size_t i = 0; i < n && t < threads; ++i) {
    while (t < threads && done >= work * static_cast<std::size_t>(t) / static_cast<std::size_t>(threads))
      split[t++] = i;
    done += busy(i);
  }
  return split;
}

/// Room for the rows up front. A row is written into room for all its candidates and trimmed, so
/// buffers left to grow double while both copies are touched: that set the process's peak memory
/// (heaptrack, 3-D block at 2 threads: 1.5 lists of transient growth). The estimate is the last
/// build's length, or at the first build the number density of the occupied cells times the ball
/// of radius r_list; the first buffer receives the others' rows at the end, so it gets room for all.
template <int dim>
void NeighbourList<dim>::reserve_buffers(int threads, std::size_t last_entries, std::size_t work_total)
{
  const std::size_t n = point_cell_.size();
  std::size_t estimate = last_entries;
  if (estimate == 0) {
    std::int64_t occupied = 0;
    for (std::int64_t c = 0; c < grid_.total; ++c) occupied += cell_start_[c + 1] > cell_start_[c];
    double cell_volume = 1.0;
    for (int d = 0; d < dim; ++d) cell_volume *= grid_.cell[d];
    constexpr double pi = 3.14159265358979323846;
    const double r2 = radius_ * radius_;
    const double ball = dim == 3 ? 4.0 / 3.0 * pi * r2 * radius_ : pi * r2;
    const double density =
        static_cast<double>(n) / (static_cast<double>(std::max<std::int64_t>(1, occupied)) * cell_volume);
    estimate = static_cast<std::size_t>(density * ball * static_cast<double>(work_total));
  }
  const std::size_t margin = 4096;  // one row's candidates beyond the rows kept
  estimate += estimate / 10 + margin;
  for (int t = 0; t < threads; ++t) {
    buffers_[t].clear();
    buffers_[t].reserve(t == 0 ? estimate : estimate / static_cast<std::size_t>(threads) + margin);
  }
}

/// Appends the row of particle i to buf: the candidates of the stencil cells within r_list, cells
/// in lexicographic order (x fastest), particles by index within a cell.
template <int dim>
void NeighbourList<dim>::fill_row(std::size_t i, const std::vector<Point>& x, const PeriodicBox<dim>& box,
                                  std::vector<std::int32_t>& buf) const
{
  const auto c = grid_.cell_of(x[i]);
  const bool boundary_row = i >= n_partners_;
  if (boundary_row && !near_[grid_.flat(c)]) return;
  const bool partners_only = boundary_row && boundary_ == BoundaryRows::partners_only;
  const auto& ncell = grid_.ncell;
  double xi[dim];
  for (int d = 0; d < dim; ++d) xi[d] = x[i][d];
  // Distinct stencil cells per axis (a periodic axis with few cells must not repeat one).
  std::array<std::array<std::int64_t, kStencil>, dim> axis;
  std::array<int, dim> count;
  for (int d = 0; d < dim; ++d) {
    count[d] = 0;
    for (int o = -kCellsPerRadius; o <= kCellsPerRadius; ++o) {
      std::int64_t k = c[d] + o;
      if (box.periodic[d])
        k = ((k % ncell[d]) + ncell[d]) % ncell[d];
      else if (k < 0 || k >= ncell[d])
        continue;
      bool seen = false;
      for (int q = 0; q < count[d]; ++q) seen = seen || axis[d][q] == k;
      if (!seen) axis[d][count[d]++] = k;
    }
    std::sort(axis[d].begin(), axis[d].begin() + count[d]);
  }
  // Along x (the fastest flat index) consecutive cells form one contiguous run of candidates; a
  // partners-only row takes each cell's partners alone (its boundary particles follow them).
  std::array<std::array<std::int64_t, 2>, kStencil> run;
  int n_runs = 0;
  for (int q = 0; q < count[0]; ++q) {
    if (!partners_only && n_runs > 0 && axis[0][q] == run[n_runs - 1][1] + 1)
      run[n_runs - 1][1] = axis[0][q];
    else
      run[n_runs++] = {axis[0][q], axis[0][q]};
  }
  // The candidate spans [s0, s1) of the sorted particles: one per run and stencil row.
  constexpr int kMaxSpans = (dim == 3 ? kStencil * kStencil : kStencil) * kStencil;
  std::array<std::array<std::int64_t, 2>, kMaxSpans> span;
  int n_spans = 0;
  std::int64_t candidates = 0;
  std::array<int, dim> m{};
  for (;;) {
    std::array<std::int64_t, dim> k;
    for (int d = 1; d < dim; ++d) k[d] = axis[d][m[d]];
    for (int rr = 0; rr < n_runs; ++rr) {
      k[0] = run[rr][0];
      const std::int64_t s0 = cell_start_[grid_.flat(k)];
      k[0] = run[rr][1];
      const std::int64_t s1 = partners_only ? partner_end_[grid_.flat(k)] : cell_start_[grid_.flat(k) + 1];
      if (s1 > s0) {
        span[n_spans++] = {s0, s1};
        candidates += s1 - s0;
      }
    }
    int d = 1;
    while (d < dim && ++m[d] >= count[d]) m[d] = 0, ++d;
    if (d == dim) break;
  }
  const double r2 = radius_ * radius_;
  double L[dim], Lh[dim];  // minimum image as a select: Lh = L/2 on periodic axes, inf otherwise
  for (int d = 0; d < dim; ++d) {
    L[d] = box.periodic[d] ? box.length[d] : 0.0;
    Lh[d] = box.periodic[d] ? 0.5 * box.length[d] : std::numeric_limits<double>::infinity();
  }
  const double* xs = xs_.data();
  // Written through a pointer into room for every candidate, then trimmed: no per-span insert.
  const std::size_t start = buf.size();
  buf.resize(start + static_cast<std::size_t>(candidates));
  std::int32_t* out = buf.data() + start;
  std::int64_t hits = 0;
  constexpr int chunk = 16;
  double r2s[chunk];
  for (int sp = 0; sp < n_spans; ++sp) {
    const std::int64_t s0 = span[sp][0], s1 = span[sp][1];
    for (std::int64_t s = s0; s < s1; s += chunk) {
      const int len = static_cast<int>(std::min<std::int64_t>(chunk, s1 - s));
#pragma omp simd
      for (int q = 0; q < len; ++q) {
        double d2 = 0.0;
        for (int d = 0; d < dim; ++d) {
          double dd = xs[dim * (s + q) + d] - xi[d];
          dd = dd > Lh[d] ? dd - L[d] : (dd < -Lh[d] ? dd + L[d] : dd);
          d2 += dd * dd;
        }
        r2s[q] = d2;
      }
      // Branch-free compaction (about 1 candidate in 4 is a neighbour: a branch would mispredict).
      for (int q = 0; q < len; ++q) {
        out[hits] = sorted_[s + q];
        hits += r2s[q] < r2;
      }
    }
  }
  buf.resize(start + static_cast<std::size_t>(hits));
}

/// One row per particle: each thread fills its own buffer for a contiguous range of rows, then the
/// buffers are concatenated (rows do not depend on the split, so any thread count gives the same
/// lists).
template <int dim>
void NeighbourList<dim>::fill_rows(const std::vector<Point>& x, const PeriodicBox<dim>& box, int threads,
                                   const std::vector<std::size_t>& split, std::size_t work_total)
{
  const std::size_t n = x.size();
  if (static_cast<int>(buffers_.size()) < threads) buffers_.resize(threads);
  const std::size_t last_entries = rows_.index.size();  // the previous list (0 at the first build)
  buffers_[0].swap(rows_.index);  // reuse the old list's storage for the first range
  reserve_buffers(threads, last_entries, work_total);
  std::vector<std::size_t> first(threads + 1, n);
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const std::size_t begin = nt == threads ? split[t] : n * t / nt, end = nt == threads ? split[t + 1] : n * (t + 1) / nt;
    first[t] = begin;
    auto& buf = buffers_[t];
    buf.clear();
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t start = buf.size();
      fill_row(i, x, box, buf);
      if (i >= n_partners_) {  // a boundary particle with no fluid neighbour keeps an empty row
        bool partner = false;
        for (std::size_t k = start; k < buf.size() && !partner; ++k)
          partner = static_cast<std::size_t>(buf[k]) < n_partners_;
        if (!partner) buf.resize(start);
      }
      rows_.offset[i + 1] = static_cast<std::int64_t>(buf.size() - start);
    }
  }
  for (std::size_t i = 0; i < n; ++i) rows_.offset[i + 1] += rows_.offset[i];
  // Ranges are in thread order: append ranges 1.. to the first buffer, which becomes the list.
  for (int t = 1; t < threads; ++t)
    if (first[t] < n) buffers_[0].insert(buffers_[0].end(), buffers_[t].begin(), buffers_[t].end());
  rows_.index.swap(buffers_[0]);
}

template <int dim>
std::size_t NeighbourList<dim>::bytes() const
{
  std::size_t buffers = 0;
  for (const auto& b : buffers_) buffers += b.capacity() * sizeof(std::int32_t);
  return buffers + rows_.offset.capacity() * sizeof(std::int64_t) + rows_.index.capacity() * sizeof(std::int32_t) +
         (cell_start_.capacity() + fill_.capacity() + partner_end_.capacity() + point_cell_.capacity()) *
             sizeof(std::int64_t) +
         xs_.capacity() * sizeof(double) + sorted_.capacity() * sizeof(std::int32_t) + near_.capacity() +
         near_tmp_.capacity();
}

namespace {

/// Spreads the low 21 (3-D) or 32 (2-D) bits of v so that dim keys interleave.
template <int dim>
std::uint64_t spread_bits(std::uint64_t v)
{
  if constexpr (dim == 3) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
  } else {
    v &= 0xffffffffULL;
    v = (v | v << 16) & 0x0000ffff0000ffffULL;
    v = (v | v << 8) & 0x00ff00ff00ff00ffULL;
    v = (v | v << 4) & 0x0f0f0f0f0f0f0f0fULL;
    v = (v | v << 2) & 0x3333333333333333ULL;
    v = (v | v << 1) & 0x5555555555555555ULL;
  }
  return v;
}

}  // namespace

template <int dim>
std::vector<std::int32_t> morton_order(const std::vector<Eigen::Matrix<double, dim, 1>>& x, std::size_t begin,
                                       std::size_t end, double cell)
{
  std::vector<std::int32_t> perm(x.size());
  std::iota(perm.begin(), perm.end(), 0);
  if (end <= begin + 1) return perm;
  Eigen::Matrix<double, dim, 1> lo = x[begin];
  for (std::size_t i = begin; i < end; ++i) lo = lo.cwiseMin(x[i]);
  std::vector<std::pair<std::uint64_t, std::int32_t>> keys(end - begin);
  const double max_coord = (dim == 3) ? 2097151.0 : 4294967295.0;
  for (std::size_t i = begin; i < end; ++i) {
    std::uint64_t key = 0;
    for (int d = 0; d < dim; ++d) {
      const double c = std::min(std::floor((x[i][d] - lo[d]) / cell), max_coord);
      key |= spread_bits<dim>(static_cast<std::uint64_t>(std::max(c, 0.0))) << d;
    }
    keys[i - begin] = {key, static_cast<std::int32_t>(i)};
  }
  std::sort(keys.begin(), keys.end());
  for (std::size_t i = begin; i < end; ++i) perm[i] = keys[i - begin].second;
  return perm;
}

template <int dim>
NeighbourRows brute_force_neighbours(const std::vector<Eigen::Matrix<double, dim, 1>>& x, double radius,
                                     const PeriodicBox<dim>& box)
{
  NeighbourRows rows;
  const std::size_t n = x.size();
  rows.offset.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      Eigen::Matrix<double, dim, 1> dx = x[j] - x[i];
      box.minimum_image(dx);
      if (dx.squaredNorm() < radius * radius) rows.index.push_back(static_cast<std::int32_t>(j));
    }
    rows.offset[i + 1] = static_cast<std::int64_t>(rows.index.size());
  }
  return rows;
}

template class NeighbourList<2>;
template class NeighbourList<3>;
template std::vector<std::int32_t> morton_order<2>(const std::vector<Eigen::Vector2d>&, std::size_t, std::size_t,
                                                   double);
template std::vector<std::int32_t> morton_order<3>(const std::vector<Eigen::Vector3d>&, std::size_t, std::size_t,
                                                   double);
template NeighbourRows brute_force_neighbours<2>(const std::vector<Eigen::Vector2d>&, double,
                                                 const PeriodicBox<2>&);
template NeighbourRows brute_force_neighbours<3>(const std::vector<Eigen::Vector3d>&, double,
                                                 const PeriodicBox<3>&);

}  // namespace sphfem::sph::fluid
