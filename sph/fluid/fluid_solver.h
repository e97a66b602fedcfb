// Weakly compressible corrected-SPH fluid (Bonet et al. 2004, Sec. 5, Eqs. 20-35).
//
// Each step is assembled from what the scene declares (architecture.md, "skip what a scene
// doesn't need") and printed in the run log:
//   kick+drift                v += dt/2 a, x += dt v (Eq. 12, kick-drift-kick form)
//   neighbour_list            Verlet list, rebuilt when the particles have moved half the skin;
//                             Morton reordering every sph.reorder_every steps; periodic wrap
//   density                   constant h: rho_a = sum_b m_b W(x_a - x_b, h) (Eq. 20);
//                             variable h: per-particle Newton solve of rho_a(h_a) h_a^d = rho_a(t0) h_a(t0)^d
//                             (Eqs. 20, 25) and Omega_a (Eq. 27)
//   pressure                  Tait, Eq. (34), and internal energy pi(rho), Eq. (22)
//   wall_pressure             rigid boundary particles (walls, cylinder): Tait pressure of their own
//                             summation density, or extrapolated from the fluid (Adami, Hu & Adams 2012,
//                             J. Comput. Phys. 231, 7057, Eq. 27), see "Rigid boundaries" below; only with walls
//   wall_velocity             no-slip ghost velocity, the fluid velocity near the wall extrapolated linearly
//                             through the wall: v_w = -(d_w / dbar_f) sum_f v_f W_wf / sum_f W_wf, d the
//                             distances to the wall surface (Morris et al. 1997; Adami 2012 Eq. 23 uses d_w = dbar_f),
//                             only with walls and viscosity
//   velocity_gradient         grad v_a = sum_b v_b g_b(x_a) with corrected gradients of the current
//                             configuration (Eqs. 3-4, 32), sigma = 2 mu dev d (Eq. 31), only when mu > 0
//   wall_contact              short-range repulsion between fluid and boundary particles (inside the force loop)
//   force                     pressure forces, Eq. (24) or Eq. (26); viscous forces, Eq. (33), when mu > 0
//   gravity                   a += g (Eq. 10), only when g != 0
//   damping                   a -= zeta v for t < damping_until (settling runs only)
// then the second kick. dt from Eq. (13) with the acoustic, viscous and body-force limits.
//
// Sign of Eqs. (26)-(27): with grad W_a(x_b) the gradient of W(x - x_a) at x_b, Eq. (27) gives
// alpha_a = -Omega_a < 0 (dW/dr < 0); Eq. (26) then equals the symmetric form used here,
//   T_a = sum_b m_a m_b [ p_a/(Omega_a rho_a^2) grad_a W(x_a - x_b, h_a) + p_b/(Omega_b rho_b^2) grad_a W(x_a - x_b, h_b) ],
//   Omega_a = -1/(d rho_a) sum_b m_b r_ab dW/dr(r_ab, h_a)  (= 1 on a uniform lattice),
// whose pair terms are antisymmetric (momentum conserved, checked by test) and which is
// -dP_int/dx_a at rho_a h_a^d = const (checked by finite differences in tests/unit/test_fluid_forces.cpp).
//
// Viscous forces, Eq. (33) with the corrected gradients g, written per pair for a gather loop:
//   T_vis_a = sum_b V_b sigma_b g_a(x_b) = -V_a sum_b V_b [A_a gfac(r, h_a) + A_b gfac(r, h_b)] (x_a - x_b),
//   A_a = sigma_a L_a,  L_a = M_a^{-T},  M_a = sum_b V_b (x_b - x_a) (x) grad W_b(x_a),
// (the self term of g, e_a of Eq. 3, gives the A_a part), so sum_a v_a . T_vis_a = sum_a V_a sigma_a : grad v_a.
//
// Rigid boundaries (walls, cylinder): fixed boundary particles filling ceil(2h/dx) layers behind the
// surface, which complete the kernel support of the fluid near it. Their pressure, per case
// (domain.wall_pressure):
//  - "summation" (default): they are constrained particles of the same Lagrangian. Their density is
//    Eq. (20) over all neighbours and their pressure Eq. (34) with the tension cut (a wall never pulls
//    the fluid), so Eq. (24)/(26) stay the exact -dP_int/dx_a of the fluid particles and the energy
//    K + P_int + P_ext (boundary particles' P_int included) is conserved by the semi-discrete system:
//    measured 1.3e-4 relative over the 2-D dam break, impact included. A fluid particle moving into a
//    wall raises the density of the boundary particles it approaches (gamma = 7), which pushes it back,
//    so nothing leaks, with no tuning parameter (no Lennard-Jones strength or cut-off). Its weakness:
//    the boundary lattice is not pre-compressed, so next to a wall under a hydrostatic load the first
//    fluid layers compress a little more than the bulk (layer-to-layer ripples of ~4 % of rho g H).
//  - "extrapolated": the pressure is extrapolated from the fluid, p_w = [sum_f p_f W_wf + g . sum_f rho_f
//    (x_w - x_f) W_wf] / sum_f W_wf (Adami, Hu & Adams 2012, Eq. 27), floored by the summation pressure
//    above (which takes over where the extrapolation vanishes, at a free surface with the tension cut).
//    The wall pressure then carries the hydrostatic gradient and a resting column has the hydrostatic
//    pressure up to the wall (the hydrostatic_column case), but the wall force is not the gradient of
//    an energy: over the 2-D dam break the energy rises by 13 % at the impacts.
// With viscosity, both carry the no-slip ghost velocity (wall_velocity above). A last line of
// defence against leakage acts with both: an isolated particle (spray) has too few neighbours to
// compress a boundary particle, so a short-range repulsive pair potential between fluid and boundary
// particles (Monaghan 1994's (12, 4) wall force written as a potential, energy booked in P_int) acts
// inside r0 = 0.75 dx (2-D) or 0.9 dx (3-D), below the resting fluid-to-wall distance of one spacing:
// it is inactive in a resting or ordinarily flowing fluid and closes the holes of the first boundary layer
// (0.5 dx wide in 2-D, 0.71 dx in 3-D, whence the larger r0 in 3-D).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "cases/run_control.h"
#include "cases/scene.h"
#include "materials/newtonian.h"
#include "materials/tait.h"
#include "sph/fluid/fluid_setup.h"
#include "sph/fluid/neighbour_list.h"
#include "sph/kernels.h"

namespace sphfem::sph::fluid {

template <int dim>
class FluidSolver {
 public:
  using Point = Eigen::Matrix<double, dim, 1>;
  using Mat = Eigen::Matrix<double, dim, dim>;

  /// Builds the particles from the scene.
  explicit FluidSolver(const Scene& scene);
  /// Uses the given particles (tests).
  FluidSolver(const Scene& scene, FluidSetup<dim> setup);

  /// Neighbour lists, densities and accelerations at the current positions (called by the
  /// constructor; call again after changing x or v by hand).
  void initialise();
  /// One leap-frog step (kick-drift-kick) of size dt.
  void step(double dt);
  /// The force passes of a step alone: density (Eq. 20), pressure (Eq. 34), walls, forces
  /// (Eq. 24 or 25-27, viscosity Eqs. 29-33) at the current positions on the current neighbour
  /// rows, no search (bench/bench_fluid.cpp).
  void compute_forces() { (this->*compute_)(); }
  /// Runs to time.end (or max_steps), writing outputs under options.out_dir; returns the summary
  /// entry. Throws InstabilityError (last good output kept).
  nlohmann::json run(const RunOptions& options);
  /// Saves or restores the state a step carries to the next (io/checkpoint.h; fluid_checkpoint.cpp):
  /// every per-particle array in the current (Morton) particle order, the neighbour list with its
  /// build positions, the step counters and the energy accumulators.
  void checkpoint(io::StateArchive& ar);

  // Diagnostics (fluid particles).
  double kinetic_energy() const;
  /// sum_a m_a pi(rho_a) [J] over the fluid, plus the boundary particles of the summation wall model
  double internal_energy() const { return internal_energy_; }
  double gravity_potential() const;                              ///< Eq. (6), unwrapped positions [J]
  double dissipated_energy() const { return dissipated_; }       ///< viscous + damping work [J]
  double total_energy() const { return kinetic_energy() + internal_energy() + gravity_potential() + dissipated_; }
  Eigen::Vector3d momentum() const;
  double max_speed() const;
  /// Sum of the pressure + viscous internal forces, sum_a m_a (a_a - g) (zero without walls).
  Point internal_force_sum() const;

  const std::vector<std::string>& passes() const { return passes_; }
  double time_step() const { return dt_; }
  double time() const { return time_; }
  long steps_done() const { return step_count_; }
  double smoothing_length() const { return h0_; }
  double spacing() const { return spacing_; }
  const materials::Tait& equation_of_state() const { return eos_; }
  const Scene& scene() const { return scene_; }
  std::size_t n_fluid() const { return n_fluid_; }
  std::size_t size() const { return x.size(); }
  const NeighbourList<dim>& neighbour_list() const { return list_; }
  std::size_t list_builds() const { return list_.builds(); }
  std::size_t reorders() const { return reorders_; }
  double mean_neighbours() const;  ///< mean fluid row length within the kernel support (not the skin)
  std::size_t bytes_per_particle() const;
  const PeriodicBox<dim>& box() const { return box_; }
  /// Positions with the periodic wraps undone.
  Point unwrapped(std::size_t a) const { return periodic_ ? Point(x[a] - shift_[a]) : x[a]; }
  /// Particle whose id is `id` (ids are the construction order: fluid, then boundary).
  std::size_t index_of_id(std::int64_t id) const;
  /// Velocity gradient of particle a from the last viscous pass (viscous runs only).
  const Mat& velocity_gradient(std::size_t a) const { return grad_v_[a]; }
  /// The time-step limits of Eq. (13) and their minimum [s].
  struct TimeStepLimits {
    double acoustic = 0.0, viscous = 0.0, body_force = 0.0, dt = 0.0;
  };
  const TimeStepLimits& time_step_limits() const { return limits_; }

  // State, structure of arrays; particles [0, n_fluid) are fluid, the rest rigid boundary.
  std::vector<Point> x, v, acc;
  std::vector<double> mass, rho, pressure, h;
  std::vector<std::int64_t> id;

 private:
  // compute_impl: the force passes of a step, in order (named steps below).
  template <class Shape, bool periodic, bool variable, bool viscous>
  void compute_impl();
  template <class Shape, bool periodic, bool variable>
  void solve_density();
  template <class Shape, bool periodic, bool variable>
  bool density_pass(double h_valid);
  template <bool variable>
  double pressure_pass();
  template <class Shape, bool periodic, bool viscous>
  double wall_pass();
  template <class Shape, bool periodic>
  void compute_wall_static_density();
  template <class Shape, bool periodic, bool variable>
  void velocity_gradient_pass();
  template <class Shape, bool periodic, bool variable, bool viscous>
  void force_pass();
  void select_kernels();
  void update_neighbour_list(bool force);
  void reorder();
  void check_finite() const;
  /// A runaway before the neighbour search sees it (issue 15 item 6): throws InstabilityError when a
  /// fluid particle's last drift `dt v` is non-finite or longer than the kernel support 2h.
  void check_runaway(double dt, double max_step2) const;

  const Scene& scene_;
  materials::Tait eos_;
  materials::Tait wall_eos_;  ///< boundary particles (summation model): the fluid's law, tension cut
  materials::Newtonian viscosity_;
  KernelType kernel_type_;
  PeriodicBox<dim> box_;
  bool periodic_ = false, variable_ = false, viscous_ = false, gravity_ = false, corrected_ = true;
  bool extrapolated_walls_ = false;
  std::size_t n_fluid_ = 0;
  double h0_ = 0.0, spacing_ = 0.0, skin_ = 0.1, dt_ = 0.0, time_ = 0.0, damping_ = 0.0, damping_until_ = 0.0;
  long step_count_ = 0, steps_since_reorder_ = 0;
  std::size_t reorders_ = 0;
  Point g_ = Point::Zero();
  TimeStepLimits limits_;

  // Neighbour-list state (with x, the particle order, reorders_ and steps_since_reorder_): the rows
  // are rebuilt from x_build_ (the fluid positions of the last build, wrapped) and list_'s radius;
  // max_disp2_ = max |x - x_build|^2 decides the next build.
  NeighbourList<dim> list_;
  BoundaryRows boundary_rows_ = BoundaryRows::all_neighbours;  ///< partners_only for inviscid walls
  std::vector<Point> x_build_;   ///< fluid particles at the last build
  std::vector<Point> shift_;     ///< periodic wraps added to x (periodic runs)
  std::vector<double> wall_static_rho_;  ///< boundary: sum over boundary neighbours m_b W (partners_only)
  std::vector<std::uint8_t> near_wall_;  ///< fluid: a boundary particle within r0 at the last density pass
  std::vector<double> q_;        ///< p / (Omega rho^2): the per-particle factor of Eqs. (24)/(26)
  std::vector<double> omega_;    ///< Omega_a of Eq. (27) (variable h)
  std::vector<double> rho_h_;    ///< rho_a(t0) h_a(t0)^d of Eq. (25) (variable h)
  std::vector<Mat> stress_l_;    ///< A_a = sigma_a L_a (viscous)
  std::vector<Mat> grad_v_;      ///< grad v_a (viscous)
  std::vector<Point> wall_normal_;     ///< boundary particles: normal towards the fluid (viscous)
  std::vector<double> wall_distance_;  ///< boundary particles: distance to the wall surface (viscous)
  std::vector<Point> scratch_point_;
  std::vector<double> scratch_scalar_;
  std::vector<std::int64_t> scratch_id_;
  std::vector<Mat> scratch_mat_;
  double contact_range_ = 0.0, contact_strength_ = 0.0;  ///< wall contact r0 [m] and D [m^2/s^2]
  double image_length_[3], image_half_[3];  ///< periodic length and half of it per axis (0 and inf: not periodic)
  double max_disp2_ = 0.0;
  double internal_energy_ = 0.0, dissipated_ = 0.0, viscous_power_ = 0.0, damping_power_ = 0.0;
  mutable std::int64_t bad_particle_ = -1;
  std::vector<std::string> passes_;
  void (FluidSolver::*compute_)() = nullptr;
};

/// Builds the solver from the scene, runs it and returns the summary entry.
template <int dim>
nlohmann::json run_sph_fluid(const Scene& scene, const RunOptions& options);

}  // namespace sphfem::sph::fluid
