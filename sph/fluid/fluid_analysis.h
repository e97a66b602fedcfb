// Case metrics of the fluid runs against analytic solutions (issue 6, item 5).
//
//   Poiseuille flow between plates y = 0 and y = L, driven by a body force F along x (Morris, Fox &
//   Zhu 1997, J. Comput. Phys. 136, 214-226, Eq. 21): starting from rest,
//     v_x(y, t) = F/(2 nu) y (L - y) - sum_{n >= 0} 4 F L^2 / (nu pi^3 (2n+1)^3) sin((2n+1) pi y / L)
//                                     exp(-(2n+1)^2 pi^2 nu t / L^2).
//   Taylor-Green vortex on the periodic square [0, L]^2 (Taylor & Green 1937): u = U e^{-2 nu k^2 t}
//   (sin kx cos ky, -cos kx sin ky), k = 2 pi / L; the SPH amplitude is the projection of the
//   particle velocities on that mode.
//   Hydrostatic column: p = rho0 g (H - y) below the free surface at the initial column height H.
#pragma once

#include <vector>

#include "sph/fluid/fluid_solver.h"

namespace sphfem::sph::fluid {

/// Morris et al. (1997) Eq. (21); `terms` odd modes of the transient.
double poiseuille_velocity(double y, double t, double force, double nu, double L, int terms = 200);

struct LayerProfile {
  std::vector<double> y;         ///< mean height of the layer [m]
  std::vector<double> value;     ///< mean SPH value in the layer
  std::vector<double> exact;     ///< analytic value at y
  std::vector<int> count;        ///< particles in the layer
  double max_error_rel = 0.0;    ///< max_layers |value - exact| / scale
  double rms_error_rel = 0.0;    ///< rms over layers / scale
  double max_error_global = 0.0; ///< hydrostatic: max |value - exact| / (rho0 g H) over layers deeper than 2h
};

/// Poiseuille: layer means of v_x against Eq. (21) at the solver's time; errors relative to the
/// steady centreline speed F L^2 / (8 nu).
template <int dim>
LayerProfile poiseuille_profile(const FluidSolver<dim>& s);

/// Taylor-Green: amplitude of the mode, sum_a m_a v_a . phi(x_a) / sum_a m_a phi(x_a) . phi(x_a).
template <int dim>
double taylor_green_amplitude(const FluidSolver<dim>& s);

/// Analytic decay rate of the Taylor-Green velocity, 2 nu k^2 [1/s].
double taylor_green_decay_rate(double nu, double L);

/// Hydrostatic column: layer means of p against rho0 |g| (H - y), H the initial column height.
/// max/rms_error_rel: relative to the local rho0 |g| (H - y), over the layers at depth >= H/4;
/// max_error_global: relative to the bottom pressure rho0 |g| H, over the layers deeper than one
/// kernel support 2h. Near the free surface the kernel is truncated and the summation density
/// deficient, which shifts the pressure by O(dx) (first order, shrinking under refinement);
/// layers holding fewer than half the particles of a full layer are left out.
template <int dim>
LayerProfile hydrostatic_profile(const FluidSolver<dim>& s);

/// Largest x of the fluid particles (surge front of the dam breaks) [m].
template <int dim>
double surge_front(const FluidSolver<dim>& s);

/// Depth [m] by which fluid particle a lies behind a wall surface (the open top excepted) or inside
/// the cylinder obstacle; <= 0 when it is in the fluid region.
template <int dim>
double wall_penetration(const FluidSolver<dim>& s, std::size_t a);

/// Fluid particles that leaked: deeper behind a wall surface than the first layer of boundary
/// particles (half a spacing). A particle pressed against a wall can sit a fraction of a spacing
/// past the geometric surface (the particle wall resolves it to O(dx)); behind the first boundary
/// layer it has passed through the wall. Zero means no leakage.
template <int dim>
std::size_t particles_outside(const FluidSolver<dim>& s);

/// Largest wall_penetration over the fluid particles, as a fraction of the spacing.
template <int dim>
double max_wall_penetration(const FluidSolver<dim>& s);

/// Least-squares slope of ln(a) against t.
double log_slope(const std::vector<double>& t, const std::vector<double>& a);

}  // namespace sphfem::sph::fluid
