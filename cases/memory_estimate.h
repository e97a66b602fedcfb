// Memory preflight (issue 15 item 3): the memory a run will need, estimated from the scene alone
// before any array exists, against what the machine can give; a run that would not fit is refused
// as bad input (exit 2) naming the spacing, the estimate and what is available, instead of ending
// in std::bad_alloc (or the kernel's OOM killer) minutes into its set-up.
//
// Counts, analytic from the geometry and the spacing (the divisions the builders choose):
//   solid cylinder  ((n+1)^2 + 4 n m) (n_l + 1) nodes, cases/node_set.h cylinder_divisions
//   solid box       prod_d (n_d + 1) nodes, n_d = max(1, round(size_d / spacing))
//   fluid           the block lattice prod_d n_d less the lattice points inside a cylinder obstacle,
//                   the wall slabs prod_d (n_dom,d + layers below + above) - prod_d n_dom,d with
//                   layers = ceil(2 h / spacing) on the non-periodic faces (none at an open top),
//                   and the obstacle's rings, as sph/fluid/fluid_setup.cpp builds them.
// Neighbours per particle: the lattice points within the interaction radius R, the continuum
// count (4/3) pi (R / spacing)^3 - 1 in 3-D, pi (R / spacing)^2 - 1 in 2-D, with R = 2 h = 2 kappa
// spacing (both kernels have support 2h) for solids and R = 2 h (1 + sph.neighbour_skin) for the
// fluid's Verlet list. Interior particles have that many; surface particles fewer, so the count is
// an upper bound (measured means: 32.5 / 33.9 at kappa = 1.0 against 33.5; 102 / 111 at 1.5
// against 113, the oscillating cylinder at 17k / 131k nodes).
// Bytes: fixed + nodes (per_node + per_neighbour x neighbours), with the measured constants of
// memory_estimate.cpp (peak resident set of `sphfem run`, outputs included).
#pragma once

#include <string>

#include "cases/scene.h"

namespace sphfem {

/// Particle counts of a fluid scene, as sph/fluid/fluid_setup.cpp builds them.
struct FluidCounts {
  double fluid = 0;     ///< block lattice points outside the obstacle
  double wall = 0;      ///< planar-wall slab particles
  double obstacle = 0;  ///< cylinder-obstacle ring particles
  int wall_layers = 0;
  double total() const { return fluid + wall + obstacle; }
};

/// Node count of a solid scene's node set (build_node_set<dim>(scene).size()), without building it.
double solid_node_count(const Scene& scene);
/// Particle counts of a fluid scene (build_fluid_setup<dim>(scene)), without building it.
FluidCounts fluid_particle_count(const Scene& scene);

/// Interior neighbours per particle within `radius_over_spacing` spacings (continuum lattice count).
double lattice_neighbours(int dimension, double radius_over_spacing);

struct MemoryEstimate {
  std::string solver;       ///< "sph" (solid), "fem", "fluid"
  double nodes = 0;         ///< nodes / particles (fluid: fluid + boundary)
  double fluid = 0;         ///< fluid particles (fluid scenes)
  double neighbours = 0;    ///< per particle (0 for fem)
  double fixed_bytes = 0;   ///< the process before the first node (libraries, output writers)
  double bytes_per_node = 0;  ///< at `neighbours`
  double bytes = 0;         ///< fixed_bytes + nodes x bytes_per_node
  /// "1.23 GB: 130563 nodes x (1302 B + 33.5 neighbours x 8.1 B) + 159 MB fixed"
  std::string describe() const;
};

/// The estimate for `solver` ("sph" or "fem"; fluid scenes always "sph").
MemoryEstimate estimate_memory(const Scene& scene, const std::string& solver);

/// What this process can allocate: the smaller of /proc/meminfo MemAvailable and the cgroup limit
/// (v2 memory.max of the process's cgroup, v1 memory.limit_in_bytes); `source` names which.
struct AvailableMemory {
  double bytes = 0;     ///< +inf when nothing could be read
  std::string source;   ///< "MemAvailable (/proc/meminfo)", "cgroup memory.max (/sys/fs/cgroup/...)", ...
};
AvailableMemory available_memory();

/// Throws CaseError (exit 2) when `estimate` exceeds `available`, naming the case file, the key
/// discretisation.spacing and its value, the estimate and what is available.
void check_memory(const Scene& scene, const MemoryEstimate& estimate, const AvailableMemory& available);

/// estimate_memory + available_memory + check_memory: every run path calls it before building.
MemoryEstimate preflight_memory(const Scene& scene, const std::string& solver);

/// "1.23 GB" / "456 MB" / "12.3 PB" (decimal units).
std::string format_bytes(double bytes);

}  // namespace sphfem
