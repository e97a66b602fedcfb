// Total-Lagrangian corrected-SPH solid (Bonet et al. 2004, Sec. 4, Eqs. 14-19).
//
// Set-up (once): fixed reference neighbour lists and corrected reference gradients (Eqs. 2-4).
// Each step, assembled from what the scene declares (architecture.md, "skip what a scene doesn't
// need"), runs
//   deformation_gradient+stress  F_a by Eq. (16), P_a = rho0 dpi/dF by Eq. (18) from materials/
//   internal_force               T_a by Eq. (17), a_a = -T_a / m_a (Eq. 9)
//   gravity                      a_a += g (Eq. 10), only when g != 0
//   fixed_nodes                  a = v = 0 on tagged nodes, only when some are fixed
//   hourglass_control            Ganzenmueller (2015) penalty force, only when sph.hourglass_coefficient > 0
//                                (sph/hourglass.h; off by default)
//   manufactured_source          only when scene.manufactured (verification/manufactured.h): particles within
//                                manufactured.layer * h of the prescribed faces follow phi(X, t_{n+1}) after
//                                the drift; the others get a += (V b0(X, t_{n+1}) + free-face load) / m,
//                                evaluated at the time of the force, so the scheme stays second order
// inside a leap-frog step (Eq. 12) written in kick-drift-kick form, which is the same scheme with
// velocities also available at whole steps for the diagnostics, and dt from Eq. (13).
#pragma once

#include <csignal>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "cases/node_set.h"
#include "cases/run_control.h"
#include "cases/scene.h"
#include "io/step_limit.h"
#include "materials/solid_material.h"
#include "sph/corrected_gradient.h"
#include "sph/hourglass.h"
#include "sph/rigid_wall.h"
#include "verification/manufactured.h"

namespace sphfem::io {
class StateArchive;
}
namespace sphfem::parallel {
class Halo;
class OutputPiece;
}

namespace sphfem::sph {

template <int dim, class Law>
class TotalLagrangianSolid {
 public:
  using Point = Eigen::Matrix<double, dim, 1>;
  using Mat = Eigen::Matrix<double, dim, dim>;
  using History = typename Law::History;
  /// The two neighbour passes work on columns padded to the SIMD width (4 doubles in 3-D, one
  /// AVX register; 2 in 2-D): the per-pair update of Eqs. (16)-(17) is then dim packet FMAs.
  static constexpr int padded_dim = dim == 3 ? 4 : dim;
  using PaddedVec = Eigen::Matrix<double, padded_dim, 1>;
  using PaddedMat = Eigen::Matrix<double, padded_dim, dim>;  ///< rows dim..padded_dim-1 are zero

  TotalLagrangianSolid(const Scene& scene, const NodeSet<dim>& nodes, Law law);

  /// F_a (Eq. 16) and P_a (Eq. 18) at every particle from the current positions; returns the
  /// strain energy sum_a V_a W(F_a) (0 unless `with_energy`: a step between outputs skips it).
  /// Commits the material history when `commit`.
  double deformation_and_stress(bool commit, bool with_energy = true);
  /// sum_a V_a W(F_a) of the current F and committed history (what deformation_and_stress returns).
  double strain_energy() const;
  /// a_a = (-T_a + m_a g) / m_a with T_a from Eq. (17); zero on fixed nodes. A manufactured run
  /// adds its source at time() on the free particles and zeroes a on the driven ones.
  void accelerations();
  /// Sets P_a and the corrected stress Q_a = V_a P_a L_a that accelerations() gathers.
  void set_stress(std::size_t a, const Mat& Pa)
  {
    P[a] = Pa;
    Q[a].template topRows<dim>() = nodes_.volume[a] * Pa * grad_.correction[a];  // padding rows stay 0
  }
  /// One leap-frog step (kick-drift-kick) of size dt, from time() to time() + dt.
  void step(double dt) { step_to(time_ + dt, dt); }
  /// One leap-frog step of size dt ending at time t (the run loop's exact output times).
  void step_to(double t, double dt);
  /// Step k to time t: step_to(t, dt), then the runaway check (throws InstabilityError naming
  /// step, time, particle / element and quantity).
  void advance(long k, double t, double dt)
  {
    step_to(t, dt);
    check_state(k, t);
  }
  double time() const { return time_; }
  /// The manufactured source (scene.manufactured.enabled, 3-D), else null.
  const mms::Source* manufactured() const { return mms_ ? &*mms_ : nullptr; }
  /// Errors against the manufactured solution now: displacements and first Piola P_a of the free
  /// particles, weights V_a (requires manufactured()).
  mms::Errors manufactured_errors() const;

  /// Runs to time.end (or max_steps), writing outputs under options.out_dir; returns the
  /// summary entry. Throws InstabilityError (last good output kept).
  nlohmann::json run(const RunOptions& options);

  /// Saves or restores the state a step carries to the next (io/checkpoint.h; defined in
  /// total_lagrangian_checkpoint.cpp): x, v, acc, F, P, Q, the J2 history, the plastic dissipation
  /// and the time. The rest (gradients, masses, masks) is rebuilt from the case.
  void checkpoint(io::StateArchive& ar);

  const std::vector<std::string>& passes() const { return passes_; }
  double time_step() const { return dt_; }
  /// The step of the state of the last stress pass: the stable step alpha beta h0 / c_L,max
  /// (sph/stable_step.h), shortened by the strain-increment bound (the last step's strain rate and
  /// the wall contact's), or time.step when set. The run loop asks it once before every step.
  double current_stable_dt() const;
  /// max_a w_a rho0 c_L^2 over the particles at the last stress pass [Pa] (materials/wave_speed.h,
  /// w_a the per-particle operator weight of sph/stable_step.h).
  double lagrangian_modulus_max() const { return lagrangian_modulus_max_; }
  /// beta of sph/stable_step.h and the safety factor alpha in use.
  double step_factor() const { return step_factor_; }
  /// w_a of sph/stable_step.h (operator_row_weights), per particle in node order.
  const std::vector<double>& operator_weights() const { return operator_weight_; }
  /// The particle that sets the stable step of the committed state: the argmax of the step's
  /// reduction w_a rho0 c_L,a^2 (io/step_limit.h; summary.json `step_limit`). Collective under MPI.
  io::StepLimit step_limit() const;
  double courant() const { return courant_; }
  double wave_speed() const { return wave_speed_; }

  // State, structure of arrays in node order.
  std::vector<Point> x, v, acc;
  std::vector<Mat> F, P;
  std::vector<PaddedMat> Q;  ///< V_a P_a L_a, the corrected stress of Eq. (17) times the volume (padded)
  std::vector<double> mass;
  const ReferenceGradients<dim>& gradients() const { return grad_; }
  const NodeSet<dim>& nodes() const { return nodes_; }

  /// Cauchy stress (Eq. 19) at every particle, 3x3 (plane strain: sigma_33 included).
  std::vector<materials::Mat3> cauchy_stress() const;
  std::vector<materials::Mat3> deformation_gradient3() const;

 private:
  void check_state(long step, double time) const;
  /// id, x, P of the free particles now (manufactured runs; the temporal study reads it).
  void write_manufactured_state(const std::string& path) const;
  /// The law at particle a from the current F and the committed history.
  materials::StressResponse committed_response(std::size_t a) const;
  /// The F + stress pass; the strain energy (a log per particle) only `with_energy`: a step
  /// between output times does not need it (the plastic dissipation is accumulated every step).
  template <bool with_energy>
  double deformation_and_stress_pass(bool commit);
  /// The per-particle bodies of the passes, shared by the separate passes and fused_step():
  /// y_a = V_a (x_a - X_a) (the Eq. 16 gather input); P_a, Q_a of particle a at F_a, adding V_a W
  /// (with_energy) and V_a D to the sums and a to `bad` when the law fails; the internal-force
  /// acceleration -T_a / m_a (Eq. 17). `commit`: the law updates the history in place
  /// (history_[a]), else it writes the scratch history_new_[a] and history_ stays.
  /// F_a (Eq. 16) of particle a from the gather of row a; the block's laws then run at F[a]
  /// (deformation_and_stress_block), and commit_stress stores P_a, Q_a and adds to the sums and
  /// bounds what the response gives.
  void deformation_at(std::size_t a);
  template <bool with_energy>
  void commit_stress(std::size_t a, const materials::Mat3& P3, double s2, double energy_density,
                     double dissipation_density, double wave_modulus, bool commit, double& energy,
                     double& dissipation, std::int64_t& bad, double& wave, double& strain);
  /// Every pass over F and the law runs in blocks of kStressLanes particles: F of the block (the
  /// gathers), then its laws, through the law's evaluate_lanes (one SIMD lane per particle).
  /// `ids[l]`, l < m <= kStressLanes, are the particles.
  static constexpr int kStressLanes = 8;
  struct Consecutive {  ///< particles a0, a0 + 1, ...
    std::size_t a0;
    std::size_t operator[](int l) const { return a0 + static_cast<std::size_t>(l); }
  };
  struct Listed {  ///< particles ids[0], ids[1], ... (a rank's owned, interior or boundary rows)
    const std::int32_t* ids;
    std::size_t operator[](int l) const { return static_cast<std::size_t>(ids[l]); }
  };
  template <class Count>
  static std::size_t stress_blocks(Count n)
  {
    return (static_cast<std::size_t>(n) + kStressLanes - 1) / kStressLanes;
  }
  template <class Count>
  static int block_size(std::size_t b, Count n)
  {
    return static_cast<int>(std::min<std::size_t>(kStressLanes, static_cast<std::size_t>(n) - b * kStressLanes));
  }
  template <bool with_energy, class Ids>
  void deformation_and_stress_block(const Ids& ids, int m, bool commit, double& energy, double& dissipation,
                                    std::int64_t& bad, double& wave, double& strain);
  Point internal_acceleration_at(std::size_t a) const;
  /// step_to's passes in one parallel region (kick + drift + wall + y, F + stress, force + gravity +
  /// fixed + kick; two barriers), used when no hourglass control and no manufactured source is set.
  void fused_step(double dt);

  // MPI (issue 14 item 2; parallel/halo.h): under mpirun with more than one rank, each rank steps
  // the particles it owns (parallel/partition.h) with the serial per-particle code and receives
  // the halo values y_b (before Eq. 16) and Q_b (before Eq. 17) of its rows' other particles, and
  // with hourglass control x_b and F_b (sph/hourglass.h).
  /// The partition and the halo (constructor; refuses what the distributed step lacks).
  void setup_distributed();
  /// fused_step over the owned rows, exchanging the halo fields overlapped with the interior rows.
  void fused_step_distributed(double dt);
  /// Master thread: x_b and F_b of the halo (what the hourglass force reads besides Q_b).
  void exchange_hourglass_fields();
  /// The initial F, stress and accelerations over the owned rows (the serial run's start()).
  void start_distributed();
  /// contact_rate_ of the committed x, v over this rank's particles, max-reduced over the ranks
  /// (the start and the general step; the fused steps reduce it in their last loop).
  void update_contact_rate();
  /// Collective: the owned x, v, F and history of every rank into rank 0's arrays (checkpoints).
  void gather_to_root();
  /// Collective, at an output (issue 14 item 3; parallel/output_piece.h): x, v, F and history of
  /// the piece's vertices from their owners, and x, v of every particle into rank 0's arrays (the
  /// history rows). Returns the strain energy (rank 0: the node-order sum strain_energy() gives on
  /// one rank, from every owner's energy densities) and the largest plastic strain (all ranks).
  std::pair<double, double> exchange_outputs();
  /// The options of a distributed run (rank 0 alone prints; the agreed signal).
  RunOptions distributed_options(const RunOptions& options);
  /// Collective, before rank 0 writes a checkpoint (total_lagrangian_checkpoint.cpp): what
  /// checkpoint() saves, whole on rank 0, and every rank's dissipation share.
  void gather_checkpoint_state();

  const Scene& scene_;
  const NodeSet<dim>& nodes_;
  Law law_;
  Kernel<dim> kernel_;
  ReferenceGradients<dim> grad_;
  std::vector<char> fixed_;
  bool any_fixed_ = false;
  bool gravity_ = false;
  Point g_ = Point::Zero();
  std::vector<PaddedVec> weighted_displacement_;  ///< V_b (x_b - X_b), padded (Eq. 16 gather)
  std::vector<PaddedVec> reference_position_;     ///< X_b padded (w_ab = f_ab (X_a - X_b))
  std::vector<History> history_;      ///< committed history (updated in place by a committing pass)
  std::vector<History> history_new_;  ///< scratch for the non-committing passes (energy, set-up)
  double plastic_dissipation_ = 0.0;
  double dt_ = 0.0, wave_speed_ = 0.0;
  double step_factor_ = 0.0, courant_ = 0.0, lagrangian_modulus_max_ = 0.0;  ///< the stable step (stable_step.h)
  std::vector<double> operator_weight_;  ///< w_a >= 1 of operator_row_weights (stable_step.h), per particle
  /// The strain-increment bound of the step (sph/stable_step.h, "strain increment"): per particle
  /// lambda_max(C^-1) of the committed F (materials/wave_speed.h), the largest |Delta ln lambda_min|
  /// of the last committed step, that step's length, and the bound's increment epsilon.
  std::vector<double> stretch_memory_;
  double strain_increment_max_ = 0.0, last_dt_ = 0.0, strain_increment_limit_ = 0.0;
  /// max_a of RigidWall::contact_rate at the committed state (0 without a wall), and epsilon dx.
  double contact_rate_ = 0.0, contact_length_ = 0.0;
  /// Whether the last current_stable_dt was the strain-increment bound's, and the steps taken
  /// after such an answer (summary.json steps_set_by_strain_increment).
  mutable bool strain_bound_set_ = false;
  long strain_bound_steps_ = 0;
  std::int64_t bad_particle_ = -1;
  std::vector<std::string> passes_;
  std::optional<RigidWall<dim>> wall_;  ///< rigid_wall pass, only when scene.boundary.wall
  std::vector<char> wall_held_;         ///< base particles held on the wall (boundary.wall_contact = bilateral)
  std::optional<HourglassControl<dim>> hourglass_;  ///< only when sph.hourglass_coefficient > 0
  std::optional<mms::Source> mms_;                  ///< only when scene.manufactured.enabled
  std::vector<std::int32_t> mms_driven_;            ///< driven particles (acc zeroed)
  double time_ = 0.0;                               ///< time of x (and of the last accelerations())
  std::shared_ptr<parallel::Halo> halo_;            ///< only under MPI with more than one rank
  std::vector<double> dissipation_shares_;          ///< every rank's plastic_dissipation_ (rank 0, at a checkpoint)
  std::shared_ptr<parallel::OutputPiece> piece_;    ///< this rank's frame piece (with halo_)
  /// The stop signal all ranks agreed on (a max-reduction every step) and the flag it reduces.
  volatile std::sig_atomic_t agreed_signal_ = 0;
  const volatile std::sig_atomic_t* signal_source_ = nullptr;
};

/// Builds the node set, dispatches on the material once, runs, and returns the summary entry.
template <int dim>
nlohmann::json run_sph_solid(const Scene& scene, const RunOptions& options);

}  // namespace sphfem::sph
