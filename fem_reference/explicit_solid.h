// Explicit finite-strain dynamics with Q1 finite elements: the deal.II reference solver that runs
// on the SPH particles (architecture.md: vertex i == particle i; Bonet et al. 2004 Sec. 6.2 compare
// SPH with "a dynamic FE run on identical initial nodes with tri-linear 8-node hexahedra").
//
// Discretisation
//   Mesh, element, DoFs:  deal.II Triangulation from the shared NodeSet, FESystem<dim>(FE_Q<dim>(1),
//     dim), DoFHandler (q1_geometry.cpp). Reference shape gradients and JxW at the 2^dim Gauss points
//     are computed once with FEValues and stored (q1_geometry.h); the step never calls deal.II.
//   Mass:  row-sum lumped, m_i = rho0 int N_i dV = rho0 NodeSet::volume[i] -- the same masses as the
//     SPH particles (the set-up checks deal.II's int N_i dV against NodeSet::volume to 1e-12).
//   Time:  leap-frog / central difference, Eq. (12), in kick-drift-kick form (as sph/total_lagrangian),
//     with the element-by-element stable step of explicit FE codes from the current state, every step:
//     dt = alpha min_e l_e / c_e, l_e = v_e / A_e,max the element's current volume over its largest
//     face area (LS-DYNA's solid-element length; area / longest edge in 2-D), c_e = sqrt(M_tau / rho0)
//     the current wave speed bound of its Gauss points (materials/wave_speed.h: the spatial speed, so
//     the current length goes with it), alpha = time.courant or kFemCourant. Computed in the force pass
//     (one max-reduction, thread-count independent). The run loop shortens it so that output times
//     are hit exactly (cases/run_loop.h); SPH and FE keep their own clocks and share output times.
//   Internal force:  f_a = sum_e sum_q P_q grad_X N_a(X_q) JxW_q, P from materials/ (Eq. 18) through
//     law.evaluate(F, old, new); one std::visit per run into loops templated on the law; history is
//     stored per Gauss point only when Law::has_history. The element loop gathers nodal positions,
//     writes its nodal forces to a per-element buffer, and a node loop sums them over the node's
//     elements in a fixed order (OpenMP over elements, then over nodes: no atomics, no data race,
//     results independent of the thread count).
//
// Why not deal.II's MatrixFree: it evaluates operators by sum factorisation with SIMD across cells,
//   which pays off for high polynomial degree and linear(ised) operators. Here the element is Q1 (8
//   nodes, 8 Gauss points: sum factorisation saves nothing), and the cost is the nonlinear law at
//   every Gauss point (neo-Hookean / J2 return map, 60-70 % of the step: bench BM_FEM_*), which
//   MatrixFree's FEEvaluation would call the same number of times. What MatrixFree would give --
//   shape gradients and JxW computed once, no per-step deal.II calls, a race-free cell loop -- the
//   precomputed Q1Geometry and the element-buffer gather already do.
//
// Volumetric treatment (fem.volumetric)
//   "full":  F_q at the 2^dim Gauss points (full integration; locks volumetrically when kappa >> mu).
//   "mean_dilatation" (default):  F-bar / mean dilatation (de Souza Neto et al. 1996; Simo, Taylor &
//     Pister 1985). With J_q = det F_q, the element volume ratio Jbar = v_e / V_e, v_e = sum_q J_q JxW_q
//     (exact for trilinear maps), and
//         Fbar_q = (Jbar / J_q)^(1/dim) F_q,     Pi_e = sum_q JxW_q W(Fbar_q),
//     the internal force is the exact gradient of Pi_e (so the discrete energy balance is that of the
//     full scheme, and Pi_e, invariant under x -> R x + t, conserves linear and angular momentum):
//         dPi_e = sum_q JxW_q Peff_q : dF_q,
//         Peff_q = alpha_q Pbar_q + (pbar_e - p_q / J_q) cof F_q,
//     where alpha_q = (Jbar/J_q)^(1/dim), Pbar_q = P(Fbar_q), p_q = Pbar_q : Fbar_q / dim (Kirchhoff
//     pressure), pbar_e = sum_q JxW_q p_q / v_e, cof F = J F^-T. Equivalently the Kirchhoff stress is
//     tau_q = dev tau(Fbar_q) + J_q pbar_e I: the pressure is constant over the element (Q1-P0).
//     2-D is plane strain: the in-plane 2x2 F is modified (exponent 1/2), F33 = 1.
//
// Boundary conditions (from node tags, as the SPH side)
//   fixed:  nodes with a boundary.fixed tag have v = a = 0 from t = 0.
//   wall:   rigid frictionless plane (boundary.wall_point, wall_normal into the body), kinematic
//           node-on-plane contact on the normal component, the algorithm of sph/rigid_wall.h: after
//           the drift a node behind the plane (gap (x - p).n < 0) is put back on it and the normal
//           velocity into the wall is removed, v <- v - min(v.n, 0) n; tangential motion is free and
//           the node is released as soon as the internal forces give it v.n > 0. The wall removes
//           energy only at impacts (inelastic impact of the lumped contact layer, O(h/L) of the
//           normal kinetic energy); summary key wall_projections counts the node projections.
//           boundary.wall_contact = "bilateral" also holds the base-tagged nodes on the plane
//           (x <- x - g n, v <- v - (v.n) n whatever the sign: sliding, never lifting off).
//   gravity, initial velocity (uniform + spin + seeded random): cases/initial_conditions.h, shared
//           with the SPH side so both runs start from identical states.
//
// Manufactured solutions (scene.manufactured, issue 12; verification/manufactured.h; 3-D)
//   The mms::Source built with driven_layer = 0 drives the nodes on the prescribed faces (every
//   boundary face not listed in manufactured.free): Dirichlet data x = phi(X, t_{n+1}),
//   v = dphi/dt(X, t_{n+1}) set after the drift, acceleration zero, so the half kick after the
//   force keeps v = dphi/dt at whole steps. Every other node gets a_a += f_a / m_a at t_{n+1}
//   (Source::add_accelerations): f_a = V_a b0(X_a, t) plus, on the free faces, the consistent Q1
//   load of the exact traction t0 = P N. The nodal body force V_a b0(X_a) is the nodal (vertex)
//   quadrature of the consistent load int N_a b0 dV: it differs from it by O(h^2) relative, as the
//   lumped mass differs from the consistent one, so it keeps the second order of Q1 in the L2
//   displacement. The initial state is x = phi(X, 0) = X, v = dphi/dt(X, 0) at every node.
//   Errors at every output (Source::errors): nodal positions against phi over the free nodes, and
//   the stress at the 2^dim Gauss points, X_q = sum_a N_a(xi_q) X_a (Q1Geometry::quadrature_point),
//   weights JxW_q, against P(grad phi)(X_q). The solver's stress compared is Peff_q
//   (QuadratureFields::first_piola): the stress whose work dPi = sum_q JxW_q Peff_q : dF_q gives
//   the nodal forces, i.e. the discrete stress the momentum balance sees. With mean dilatation its
//   pressure is the element's constant pbar_e (Q1-P0), so the stress error is first order in L2
//   whichever of Peff and P(Fbar) is compared; for "full" Peff = P(F_q). Off (the default),
//   none of this is built and the step is the unchanged three-pass loop.
//
// Output (io::SolidRecorder, same schema as SPH: DIR/fem/history.csv, frames/fem.pvd, summary.json)
//   Gauss-point fields are projected to nodes by reference-volume-weighted averaging over the
//   elements sharing the node: f_i = sum_{e ∋ i} sum_q JxW_q f_q / sum_{e ∋ i} V_e (the element's
//   volume average, weighted by element volume). Projected fields: deformation_gradient = Fbar (the
//   F the law sees; F for "full"), cauchy_stress = tau_q / J_q from the effective stress above, and
//   the equivalent plastic strain when the law has history.
//   Runaway detection: det F_q <= 0 or a non-finite stress/energy stops the run with an
//   InstabilityError naming step, time and element; so does an energy error above 50 %. The last good
//   output is kept and the summary records status "unstable".
// MPI (issue 14; docs/method.md, "MPI"): under mpirun with more than one rank every rank holds the
//   whole node set (a deal.II parallel::shared::Triangulation partitioned by parallel/partition.h)
//   and advances only its owned nodes; it computes the forces of every cell holding one of them
//   (its own cells and one ghost layer, redundantly) and sums them per node in the serial order,
//   after one ghost exchange of positions per step (fem_mpi.h). The stable step is a max-reduction
//   (exact; the step's only collective), the strain energy and dissipation are per-rank sums over
//   owned cells reduced at outputs (rounding only: strain_energy() is this rank's share); rank 0
//   gathers the nodal state at outputs and writes them with the serial recorder (rank_recorder.h).
//   Positions, velocities, the step sequence and everything computed from them are therefore
//   bitwise those of the 1-rank run (tests/mpi/fem_mpi.cmake).
#pragma once

#include <chrono>
#include <csignal>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "cases/node_set.h"
#include "cases/run_control.h"
#include "cases/scene.h"
#include "io/step_limit.h"
#include "fem_reference/fem_mpi.h"
#include "fem_reference/q1_geometry.h"
#include "parallel/output_piece.h"
#include "materials/solid_material.h"
#include "verification/manufactured.h"

namespace sphfem::io {
class StateArchive;
}

namespace sphfem::fem {

/// Default safety factor alpha of the FE stable step min_e l_e / c_e (time.courant overrides it;
/// measured: docs/method.md, "Time step").
constexpr double kFemCourant = 0.5;

enum class Volumetric { full, mean_dilatation };

inline Volumetric parse_volumetric(const std::string& name)
{
  if (name == "mean_dilatation") return Volumetric::mean_dilatation;
  if (name == "full") return Volumetric::full;
  throw std::invalid_argument("fem.volumetric: expected \"mean_dilatation\" or \"full\", found \"" + name + "\"");
}

/// Gauss-point fields of the current state (for output and tests), index c * nq + q.
struct QuadratureFields {
  std::vector<materials::Mat3> deformation_gradient;  ///< Fbar_q (3x3; plane strain: F33 = 1)
  std::vector<materials::Mat3> first_piola;           ///< Peff_q (3x3 embedding of the dim x dim block)
  std::vector<materials::Mat3> cauchy_stress;         ///< tau_q / J_q (3x3)
  std::vector<double> equivalent_plastic_strain;      ///< only when the law has history
};

template <int dim, class Law>
class ExplicitSolid {
 public:
  using Point = Eigen::Matrix<double, dim, 1>;
  using Mat = Eigen::Matrix<double, dim, dim>;
  using History = typename Law::History;
  static constexpr int nv = Q1Geometry<dim>::nv, nq = Q1Geometry<dim>::nq;

  /// Builds the deal.II mesh and the reference factors (once), masses, initial velocity, BCs.
  ExplicitSolid(const Scene& scene, const NodeSet<dim>& nodes, Law law);

  /// Internal nodal forces f_int from the current positions x (f_int = dPi/dx); returns the strain
  /// energy Pi = sum_q JxW W(Fbar_q). Commits the Gauss-point history when `commit`.
  double internal_forces(bool commit);
  /// acc = (-f_int + m g) / m, zero on fixed nodes; with a manufactured solution plus its source
  /// at time(), zero on the driven nodes.
  void accelerations();
  /// One kick-drift-kick step of size dt from time() to t_new = time() + dt (wall projection and
  /// the manufactured drive after the drift, manufactured sources at t_new); the same arithmetic as
  /// internal_forces(true) + accelerations() between the kicks, in three fused passes (four with a
  /// manufactured solution).
  /// (The SPH solid's signature, sph/total_lagrangian.h.)
  void step_to(double t_new, double dt);
  /// The same, to time() + dt.
  void step(double dt) { step_to(time_ + dt, dt); }
  /// Step k to time t: step_to(t, dt), then the runaway check (throws InstabilityError naming step,
  /// time, particle / element and quantity).
  void advance(long k, double t, double dt)
  {
    step_to(t, dt);
    check_state(k, t);
  }
  /// Time of the current state [s] (0 after construction).
  double time() const { return time_; }

  /// Runs to time.end (or max_steps), writing outputs under options.out_dir; returns the summary
  /// entry. Throws InstabilityError (last good output kept).
  nlohmann::json run(const RunOptions& options);

  QuadratureFields quadrature_fields() const;
  /// Reference-volume-weighted nodal average of a Gauss-point field (see the banner).
  std::vector<materials::Mat3> project_to_nodes(const std::vector<materials::Mat3>& at_quadrature) const;
  std::vector<double> project_to_nodes(const std::vector<double>& at_quadrature) const;

  /// Reference Gauss-point positions X_q, index c * nq + q (the layout of QuadratureFields).
  std::vector<Point> quadrature_points() const;
  /// The manufactured solution the solver is driven by (null unless scene.manufactured.enabled).
  const mms::Source* manufactured() const { return mms_.get(); }
  /// Errors of the current state against the manufactured solution (requires manufactured()):
  /// nodal positions over the free nodes, Peff_q at the Gauss points with weights JxW_q.
  mms::Errors manufactured_errors(const QuadratureFields& fields) const;

  /// Saves or restores the state a step carries to the next (io/checkpoint.h; defined in
  /// explicit_solid_checkpoint.h): x, v, acc, f_int, the Gauss-point history, the strain energy,
  /// the plastic dissipation, the wall projections and the time.
  void checkpoint(io::StateArchive& ar);

  const Q1Geometry<dim>& geometry() const { return geom_; }
  const NodeSet<dim>& nodes() const { return nodes_; }
  const std::vector<std::string>& passes() const { return passes_; }
  double time_step() const { return dt_; }
  /// The stable step of the state of the last force pass, alpha min_e l_e / c_e (banner, "Time"),
  /// or time.step when set. The run loop asks it before every step.
  double current_stable_dt() const;
  /// max_e (c_e / l_e)^2 rho0 of the last force pass [Pa/m^2] (detail::CellSums::wave_rate).
  double wave_rate_max() const { return wave_rate_max_; }
  /// The element that sets the stable step of the last force pass: the argmax of its reduction
  /// (io/step_limit.h; summary.json `step_limit`). Collective under MPI.
  io::StepLimit step_limit() const;
  double courant() const { return courant_; }
  double wave_speed() const { return wave_speed_; }
  double strain_energy() const { return strain_energy_; }
  /// Node projections onto the wall so far.
  long wall_projections() const { return wall_projections_; }
  Volumetric volumetric() const { return volumetric_; }
  /// Element with det F <= 0 or a non-finite stress in the last internal_forces(), or -1.
  std::int64_t bad_element() const { return bad_element_; }

  // State in node order (== deal.II vertex order == SPH particle order).
  std::vector<Point> x, v, acc, f_int;
  std::vector<double> mass;
  std::vector<char> fixed;

 private:
  template <bool mean_dilatation>
  double element_forces(bool commit);
  /// The volume-weighted patch average behind project_to_nodes.
  template <class T>
  std::vector<T> patch_average(const std::vector<T>& at_quadrature, const T& zero) const;
  void check_state(long step, double time) const;
  /// Builds mms_ and the initial state x = phi(X, 0), v = dphi/dt(X, 0) (3-D only).
  void setup_manufactured();
  /// acc += source at t on the free nodes, acc = 0 on the driven ones.
  void add_manufactured_source(double t);
  /// Collective, before rank 0 writes a checkpoint under MPI (explicit_solid_checkpoint.h): the
  /// nodal state and the Gauss-point history whole on rank 0, every rank's accumulator shares.
  void gather_checkpoint_state();

  const Scene& scene_;
  const NodeSet<dim>& nodes_;
  Law law_;
  std::chrono::steady_clock::time_point construction_start_;
  Q1Geometry<dim> geom_;
  Volumetric volumetric_;
  std::vector<double> cell_force_;  ///< per element slot c * nv + a, dim components
  std::vector<double> cell_rate_, cell_length_squared_;  ///< CellSums::wave_rate, length_squared per cell (last pass)
  std::vector<History> history_, history_new_;
  bool any_fixed_ = false, gravity_ = false, wall_ = false;
  Point g_ = Point::Zero(), wall_point_ = Point::Zero(), wall_normal_ = Point::Zero();
  double strain_energy_ = 0.0, plastic_dissipation_ = 0.0;
  std::vector<char> wall_held_;  ///< base nodes held on the wall (boundary.wall_contact = "bilateral")
  long wall_projections_ = 0;
  double dt_ = 0.0, wave_speed_ = 0.0, construction_s_ = 0.0, time_ = 0.0;
  double courant_ = 0.0, wave_rate_max_ = 0.0;  ///< the stable step (banner, "Time")
  std::shared_ptr<const mms::Source> mms_;  ///< manufactured solution (3-D), null when off
  std::vector<Point> mms_points_;           ///< X_q for its stress errors (built only with mms_)
  std::int64_t bad_element_ = -1;
  std::vector<std::string> passes_;
  /// This rank's share of a run on more than one MPI rank (fem_mpi.h; banner, "MPI"), else null:
  /// node loops run over its owned nodes, the element loop over its owned and ghost cells.
  std::shared_ptr<const FemDistribution<dim>> dist_;
  /// Under MPI: the stop signal all ranks agreed on (max-reduced with the step's wave-rate
  /// reduction, so every rank stops after the same step), the flag it reduces, and every rank's
  /// accumulator shares gathered on rank 0 for a checkpoint.
  volatile std::sig_atomic_t agreed_signal_ = 0;
  const volatile std::sig_atomic_t* signal_source_ = nullptr;
  std::vector<double> strain_energy_shares_, dissipation_shares_;
  std::vector<long> projection_shares_;
  std::shared_ptr<const parallel::OutputPiece> piece_;  ///< this rank's frame piece (with dist_)
};

/// Builds the node set, dispatches on the material once, runs, and returns the summary entry.
template <int dim>
nlohmann::json run_fem_solid(const Scene& scene, const RunOptions& options);

// Instantiated in explicit_solid_{2d,3d}.cpp for the laws listed there (run_fem_solid instantiates
// every alternative of materials::SolidMaterial by itself; add a line there to drive a new law's
// class directly from tests).
extern template class ExplicitSolid<2, materials::NeoHookean>;
extern template class ExplicitSolid<3, materials::NeoHookean>;
extern template class ExplicitSolid<2, materials::J2Plasticity>;
extern template class ExplicitSolid<3, materials::J2Plasticity>;

}  // namespace sphfem::fem
