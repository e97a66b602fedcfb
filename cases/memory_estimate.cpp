#include "cases/memory_estimate.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>

namespace sphfem {

namespace {

// Measured constants: peak resident set (getrusage ru_maxrss = /proc/self/status VmHWM) of
// `sphfem run CASE --max-steps 2 --threads 1` with the case's outputs (VTU frames on), Release
// build, g++ 12.2, AMD EPYC (this project's machine), 2026-12-16; each per-node figure is the
// difference of two sizes divided by the difference of their counts, the fixed part the
// intercept (as `sphfem bench` derives bytes_per_particle / node / fluid_particle,
// outputs/bench/bench.json `derived`). Reproduce: tests/unit/test_memory_estimate.cpp prints the
// measured peak of its runs beside the estimate.
//
// SPH solid, oscillating cylinder at 0.04 / 0.02 m (17138 / 130563 nodes):
//   kappa = 1.0 (33.9 neighbours): 186.5 / 365.5 MB -> 1577 B per node, fixed 159.5 MB;
//   kappa = 1.5 (111 neighbours):  196.5 / 445.8 MB -> 2198 B per node, fixed 158.8 MB;
//   so 8.1 B per neighbour (the 8-byte pair of sph/corrected_gradient.h: a float and an index)
//   and 1302 B per node (positions, velocities, F, P, history, recorder and VTU frame buffers).
// Re-measured after the FE reference became a plugin (sphfem no longer maps libdeal.II and its
// dependencies, about 140 MB of the intercepts above; 2026-12-17): cylinder at 0.04 / 0.03 m
// (17138 / 44581 nodes): 47.8 / 91.2 MB -> 1582 B per node (the model: 1565), fixed 20.7 MB.
constexpr double kSolidFixed = 21e6;
constexpr double kSolidPerNode = 1302.0;
constexpr double kSolidPerNeighbour = 8.1;
// FE reference, the same two node sets: 241.3 / 744.1 MB -> 4432 B per node (deal.II
// triangulation, DoF handler, geometry factors of 8 Gauss points per cell), fixed 165.4 MB.
constexpr double kFemFixed = 166e6;
constexpr double kFemPerNode = 4432.0;
// Fluid, per particle of either kind (fluid and wall: the wall particles grow with the tank's
// surface), 4 B per Verlet-list neighbour (the int32 index of sph/fluid/neighbour_list.h):
//   3-D dam break past a cylinder at 0.025 / 0.0167 m (34698 / 81630 particles, 76.1 list
//   neighbours estimated): 178.8 / 206.6 MB -> 591 B per particle, fixed 158.3 MB;
//   2-D dam break at 0.00365 / 0.0018 m (6578 / 19950, 24.5): 163.6 / 172.0 MB -> 629 B, fixed 159.5 MB.
// Less 4 B per neighbour that is 287 B (3-D) and 531 B (2-D) per particle: the larger is taken, so
// that neither is under-estimated (the 3-D estimate is 41 % above its measured slope).
// Re-measured after the FE plugin and the partners-only wall rows (2026-12-17): 3-D dam break at
// 0.025 / 0.02 m (34698 / 56170): 40.1 / 50.2 MB -> 474 B per particle, intercept 23.6 MB; 2-D dam
// break at 0.00365 m (6578): 23.9 MB. With the per-particle model below (the 2-D figure, above the
// 3-D slope) a fixed 16 MB puts every measured size within 30 % (3-D +12 / +25 %, 2-D -16 %); a
// refit of the per-particle bytes for the partners-only rows is left to do (issue 15 note).
constexpr double kFluidFixed = 16e6;
constexpr double kFluidPerNode = 531.0;
constexpr double kFluidPerNeighbour = 4.0;

/// The fluid block / domain divisions of sph/fluid/fluid_setup.cpp: max(1, round(size / spacing)).
double lattice_divisions(double size, double spacing) { return std::max(1.0, std::round(size / spacing)); }

/// Block lattice points (i + 1/2) dx from the block's lower corner, less those inside the obstacle
/// cylinder (axis +y through (cx, cz)), counted column by column along z: inside the circle the
/// points of an x-column form one run of k, found from the circle's chord and then settled with
/// the set-up's own test, so that the count is exact where a point lies on the circle to rounding.
double block_points_outside_cylinder(const Scene& s, const std::array<double, 3>& n_blk,
                                     const std::array<double, 3>& dx_blk)
{
  const auto& f = s.fluid;
  const double total = n_blk[0] * n_blk[1] * n_blk[2];
  if (s.dimension != 3 || !f.cylinder) return s.dimension == 3 ? total : n_blk[0] * n_blk[1];
  const double R = f.cylinder_radius, cx = f.cylinder_centre[0], cz = f.cylinder_centre[2];
  const double lo_x = f.block_origin[0], lo_z = f.block_origin[2];
  const long nz = static_cast<long>(n_blk[2]);
  auto inside = [&](double ax, long k) {
    const double az = lo_z + (static_cast<double>(k) + 0.5) * dx_blk[2] - cz;
    return ax * ax + az * az < R * R;
  };
  double removed = 0.0;
  for (long i = 0; i < static_cast<long>(n_blk[0]); ++i) {
    const double ax = lo_x + (static_cast<double>(i) + 0.5) * dx_blk[0] - cx;
    const double w2 = R * R - ax * ax;
    if (!(w2 > 0.0)) continue;
    const double w = std::sqrt(w2);
    // Chord z in (cz - w, cz + w): k + 1/2 in ((cz - w - lo_z) / dz, (cz + w - lo_z) / dz).
    long k0 = std::clamp(static_cast<long>(std::ceil((cz - w - lo_z) / dx_blk[2] - 0.5)), 0L, nz);
    long k1 = std::clamp(static_cast<long>(std::floor((cz + w - lo_z) / dx_blk[2] - 0.5)), -1L, nz - 1);
    while (k0 > 0 && inside(ax, k0 - 1)) --k0;
    while (k0 < nz && k0 <= k1 && !inside(ax, k0)) ++k0;
    while (k1 < nz - 1 && inside(ax, k1 + 1)) ++k1;
    while (k1 >= k0 && !inside(ax, k1)) --k1;
    if (k1 >= k0) removed += static_cast<double>(k1 - k0 + 1);
  }
  return total - removed * n_blk[1];
}

/// Particles of one y-layer of the obstacle's rings (fluid_setup.cpp: radii R - (j + 1/2) ds for
/// j < layers, round(2 pi r / ds) per ring, a single axis particle where a ring would collapse).
double obstacle_ring_particles(double R, double ds, int layers)
{
  double n = 0.0;
  for (int j = 0; j < layers; ++j) {
    const double r = R - (j + 0.5) * ds;
    if (r < 0.25 * ds) {
      if (r > -0.25 * ds) n += 1.0;
      break;
    }
    n += std::max(1.0, std::round(2.0 * M_PI * r / ds));
  }
  return n;
}

double read_number_file(const std::string& path)
{
  std::ifstream is(path);
  std::string text;
  if (!(is >> text) || text == "max") return std::numeric_limits<double>::infinity();
  try {
    return std::stod(text);
  } catch (const std::exception&) {
    return std::numeric_limits<double>::infinity();
  }
}

/// The cgroup v2 path of this process ("0::/path" in /proc/self/cgroup), "" when none.
std::string cgroup_v2_path()
{
  std::ifstream is("/proc/self/cgroup");
  for (std::string line; std::getline(is, line);)
    if (line.rfind("0::", 0) == 0) return line.substr(3);
  return "";
}

}  // namespace

double solid_node_count(const Scene& s)
{
  if (s.geometry.shape == "cylinder")
    return cylinder_divisions(s.geometry.radius, s.geometry.length, s.spacing).nodes();
  double n = 1.0;
  if (s.dimension == 3) {
    for (double d : box_divisions<3>(Eigen::Vector3d(s.geometry.size.data()), s.spacing)) n *= d + 1.0;
  } else {
    for (double d : box_divisions<2>(Eigen::Vector2d(s.geometry.size[0], s.geometry.size[1]), s.spacing))
      n *= d + 1.0;
  }
  return n;
}

FluidCounts fluid_particle_count(const Scene& s)
{
  const auto& f = s.fluid;
  const int dim = s.dimension;
  std::array<double, 3> n_blk{1, 1, 1}, n_dom{1, 1, 1}, dx_blk{0, 0, 0}, dx_dom{0, 0, 0};
  double mean_dx = 0.0;
  for (int d = 0; d < dim; ++d) {
    n_blk[d] = lattice_divisions(f.block_size[d], s.spacing);
    n_dom[d] = lattice_divisions(f.domain_size[d], s.spacing);
    dx_blk[d] = f.block_size[d] / n_blk[d];
    dx_dom[d] = f.domain_size[d] / n_dom[d];
    mean_dx += dx_blk[d];
  }
  mean_dx /= dim;  // FluidSetup::spacing, dx_blk.mean()
  const double h = s.sph.smoothing_ratio * mean_dx;
  FluidCounts c;
  c.wall_layers = static_cast<int>(std::ceil(2.0 * h / mean_dx - 1e-9));
  c.fluid = block_points_outside_cylinder(s, n_blk, dx_blk);
  if (f.walls != "none") {
    double outer = 1.0, inner = 1.0;
    for (int d = 0; d < dim; ++d) {
      double layers = 0.0;
      if (!f.periodic[d]) layers = c.wall_layers + ((f.walls == "open_top" && d == 1) ? 0 : c.wall_layers);
      outer *= n_dom[d] + layers;
      inner *= n_dom[d];
    }
    c.wall = outer - inner;
  }
  if (dim == 3 && f.cylinder) c.obstacle = n_dom[1] * obstacle_ring_particles(f.cylinder_radius, mean_dx, c.wall_layers);
  return c;
}

double lattice_neighbours(int dimension, double q)
{
  return (dimension == 3 ? 4.0 / 3.0 * M_PI * q * q * q : M_PI * q * q) - 1.0;
}

std::string format_bytes(double b)
{
  static const char* unit[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (u < 6 && b >= 1000.0) b /= 1000.0, ++u;
  if (u == 6 && b >= 1000.0) return fmt::format("{:.3g} EB", b);
  return fmt::format(b >= 100.0 || u == 0 ? "{:.0f} {}" : "{:.3g} {}", b, unit[u]);
}

std::string MemoryEstimate::describe() const
{
  const std::string what = solver == "fluid" ? "particles" : "nodes";
  if (neighbours > 0.0) {
    const double per_pair = solver == "fluid" ? kFluidPerNeighbour : kSolidPerNeighbour;
    const double per_node = solver == "fluid" ? kFluidPerNode : kSolidPerNode;
    return fmt::format("{}: {:.0f} {} x ({:.0f} B + {:.1f} neighbours x {:.1f} B) + {} fixed", format_bytes(bytes), nodes,
                       what, per_node, neighbours, per_pair, format_bytes(fixed_bytes));
  }
  return fmt::format("{}: {:.0f} {} x {:.0f} B + {} fixed", format_bytes(bytes), nodes, what, bytes_per_node,
                     format_bytes(fixed_bytes));
}

MemoryEstimate estimate_memory(const Scene& s, const std::string& solver)
{
  MemoryEstimate e;
  if (s.physics == "fluid") {
    const FluidCounts c = fluid_particle_count(s);
    e.solver = "fluid";
    e.nodes = c.total();
    e.fluid = c.fluid;
    e.neighbours = lattice_neighbours(s.dimension, 2.0 * s.sph.smoothing_ratio * (1.0 + s.fluid.neighbour_skin));
    e.fixed_bytes = kFluidFixed;
    e.bytes_per_node = kFluidPerNode + kFluidPerNeighbour * e.neighbours;
  } else if (solver == "fem") {
    e.solver = "fem";
    e.nodes = solid_node_count(s);
    e.fixed_bytes = kFemFixed;
    e.bytes_per_node = kFemPerNode;
  } else {
    e.solver = "sph";
    e.nodes = solid_node_count(s);
    e.neighbours = lattice_neighbours(s.dimension, 2.0 * s.sph.smoothing_ratio);
    e.fixed_bytes = kSolidFixed;
    e.bytes_per_node = kSolidPerNode + kSolidPerNeighbour * e.neighbours;
  }
  e.bytes = e.fixed_bytes + e.nodes * e.bytes_per_node;
  return e;
}

AvailableMemory available_memory()
{
  AvailableMemory a;
  a.bytes = std::numeric_limits<double>::infinity();
  {
    std::ifstream is("/proc/meminfo");
    for (std::string line; std::getline(is, line);)
      if (line.rfind("MemAvailable:", 0) == 0) {
        std::istringstream ls(line.substr(13));
        double kb = 0.0;
        if (ls >> kb) {
          a.bytes = kb * 1024.0;
          a.source = "MemAvailable (/proc/meminfo)";
        }
      }
  }
  auto consider = [&](const std::string& path, const char* label) {
    const double limit = read_number_file(path);
    if (limit < a.bytes) {
      a.bytes = limit;
      a.source = fmt::format("cgroup {} ({})", label, path);
    }
  };
  const std::string v2 = cgroup_v2_path();
  if (!v2.empty() && v2 != "/") consider("/sys/fs/cgroup" + v2 + "/memory.max", "memory.max");
  consider("/sys/fs/cgroup/memory.max", "memory.max");
  consider("/sys/fs/cgroup/memory/memory.limit_in_bytes", "memory.limit_in_bytes");
  if (a.source.empty()) a.source = "nothing readable (/proc/meminfo, cgroup)";
  return a;
}

void check_memory(const Scene& s, const MemoryEstimate& e, const AvailableMemory& a)
{
  if (!(e.bytes > a.bytes)) return;
  throw CaseError(fmt::format(
      "{}: key 'discretisation.spacing' = {} m: the {} run needs an estimated {}, more than the {} available "
      "({}); choose a coarser spacing",
      s.file, s.spacing, e.solver == "fluid" ? "fluid" : e.solver == "fem" ? "FE" : "SPH", e.describe(),
      format_bytes(a.bytes), a.source));
}

MemoryEstimate preflight_memory(const Scene& s, const std::string& solver)
{
  const MemoryEstimate e = estimate_memory(s, solver);
  check_memory(s, e, available_memory());
  return e;
}

}  // namespace sphfem
