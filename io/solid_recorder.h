// Output of a solid run, shared by the SPH and FE solvers so that both write the same schema
// (docs/outputs.md): DIR/<solver>/history.csv, DIR/<solver>/frames/<solver>.pvd + VTU frames,
// and the solver's entry of DIR/summary.json.
//
// Conservation diagnostics (normalisations chosen so they stay meaningful when p(0) = 0):
//   momentum_drift_rel         = max_t |p(t) - p(0)| / sum_a m_a |v_a(0)|
//   support_reaction_impulse_N_s = p(t_end) - p(0) - M g t_end, bodies with supports (fixed nodes, a
//                                wall, the driven nodes of a manufactured solution) only: by Newton's
//                                second law for the whole body the change of momentum is the impulse
//                                of the external forces, gravity (M g t) and the supports' reactions,
//                                so this is the time integral of the reaction force. Such a body's
//                                momentum is not conserved, and the run summary prints this instead
//                                of the drift (issue 15 item 6); free bodies keep the drift.
//   angular_momentum_drift_rel = max_t |L(t) - L(0)| / sum_a m_a |x_a(0) x v_a(0)|  (about the origin)
//   energy_error_rel           = max_t |E(t) - E(0)| / max(E(0), max_t K(t)),
//   E = kinetic + strain + plastic dissipation + gravity potential - work of the wall (zero: frictionless).
//   energy_balance_error_rel   = |E(t_end) - E(0)| / K(0) (issue 4: K + elastic + dissipation = K0 for the
//                                Taylor bar; falls back to the energy_error_rel scale when K(0) = 0).
//
// Taylor-bar metrics (issue 4), in every history row and, at the last row, in the summary:
//   final_length_m                 largest axial (y) coordinate of any node
//   impact_radius_m                largest distance from the reference axis over the nodes tagged `base`
//                                  (the impact face: the lip radius); axis x = z = 0 for a cylinder, the
//                                  box centre line else
//   contact_radius_m               the same over the base nodes still on the wall, gap (x - p).n at most
//                                  1e-3 h (io/impact_face.h); 0 without a wall
//   lift_m                         largest gap (x - p).n of a base node above the wall (the curled-up
//                                  outer ring of the Taylor bar); 0 without a wall
//   max_equivalent_plastic_strain  max over nodes (or the solver's own maximum, e.g. over FE quadrature
//                                  points, when it passes one); 0 for elastic laws
// VTU frames are written every output.vtu_interval (every history row when 0).
//
// Under MPI (a parallel::OutputPiece of more than one rank, issue 14 item 3) the recorder lives on
// every rank: each writes its piece of every frame (its owned cells and their vertices, read from
// the state's node-indexed arrays at the piece's nodes only, io/vtu_series.h), and rank 0 alone
// the history rows, history.csv and the summary, from the x and v of every node (gathered to it by
// the solver: the momentum and energy sums run in node order, as on one rank).
//
// Manufactured runs (scene.manufactured.enabled, verification/manufactured.h) add the error norms
// against phi to every row (mms_* columns) and, at the last row, a "manufactured" block to the summary.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "cases/scene.h"
#include "io/checkpoint.h"
#include "io/history.h"
#include "io/vtu_series.h"
#include "materials/tensor.h"
#include "parallel/output_piece.h"
#include "verification/manufactured.h"

namespace sphfem::io {

template <int dim>
struct SolidState {
  using Point = Eigen::Matrix<double, dim, 1>;
  double time = 0.0;
  long step = 0;
  const std::vector<Point>* x = nullptr;
  const std::vector<Point>* v = nullptr;
  /// Nodal fields (for FE: projected from quadrature points); any may be null.
  const std::vector<materials::Mat3>* deformation_gradient = nullptr;
  const std::vector<materials::Mat3>* cauchy_stress = nullptr;
  const std::vector<double>* equivalent_plastic_strain = nullptr;
  double strain_energy = 0.0;        ///< [J]
  double plastic_dissipation = 0.0;  ///< accumulated [J]
  /// The solver's own maximum of the equivalent plastic strain (e.g. over FE quadrature points);
  /// when negative, the maximum of `equivalent_plastic_strain` over the nodes is reported.
  double max_equivalent_plastic_strain = -1.0;
  /// Errors against the manufactured solution at this time (scene.manufactured.enabled: required).
  const mms::Errors* manufactured = nullptr;

  /// The fields every solver sets at an output; the nodal fields stay null until set.
  static SolidState at(long step, double time, const std::vector<Point>& x, const std::vector<Point>& v,
                       double strain_energy, double plastic_dissipation)
  {
    SolidState s;
    s.time = time;
    s.step = step;
    s.x = &x;
    s.v = &v;
    s.strain_energy = strain_energy;
    s.plastic_dissipation = plastic_dissipation;
    return s;
  }
};

template <int dim>
class SolidRecorder {
 public:
  using Point = Eigen::Matrix<double, dim, 1>;
  /// `solver` is "sph" or "fem"; writes under out_dir/solver/.
  /// `piece` (MPI, more than one rank): this rank's piece of the frames (kept by the caller);
  /// null or one rank: the serial recorder.
  SolidRecorder(const std::string& out_dir, const std::string& solver, const Scene& scene, const NodeSet<dim>& nodes,
                const std::vector<double>& mass, const parallel::OutputPiece* piece = nullptr);

  /// Appends a history row (and a VTU frame when `frame` and output.vtu, at multiples of
  /// output.vtu_interval, or whatever the time when `last_frame`: the run ends here). With pieces:
  /// collective; on rank 0 s.x and s.v hold every node, on every rank the state's arrays hold at
  /// least the piece's nodes; the row is rank 0's only.
  void record(const SolidState<dim>& s, bool frame, bool last_frame = false);
  /// Flushes history.csv (atomically; rank 0 of a partitioned run).
  void flush() const
  {
    if (writes_history_) history_.flush();
  }
  /// Whether this recorder writes history.csv and the summary (not a rank > 0 of a partitioned run).
  bool writes_history() const { return writes_history_; }
  /// Saves or restores the recorder: rows and frames so far, the reference values and running maxima
  /// of the diagnostics (io/checkpoint.h). A restore rewrites history.csv and the .pvd to the rows and
  /// frames of the checkpoint.
  void checkpoint(StateArchive& ar);

  double momentum_drift() const { return momentum_drift_; }
  /// Whether the body has supports (fixed nodes, a wall, manufactured driven nodes).
  bool supported() const { return !supports_.empty(); }
  /// p(t) - p(0) - M g t at the last row [N s] (see the header).
  Eigen::Vector3d support_reaction_impulse() const;
  /// The run summary's momentum figure: "momentum drift 1.2e-15, angular momentum drift 3.4e-15" for
  /// a free body, "support reaction impulse |p(t) - p(0) - M g t| = 1.23e+02 N s (fixed nodes base)"
  /// for a supported one.
  std::string momentum_report() const;
  double angular_momentum_drift() const { return angular_drift_; }
  double energy_error() const { return energy_error_; }
  double initial_energy() const { return e0_; }
  double last_total_energy() const { return last_energy_; }
  double last_kinetic_energy() const { return last_kinetic_; }
  std::size_t tip() const { return tip_; }
  const std::string& directory() const { return dir_; }
  std::size_t frames() const { return series_.size(); }

  /// Common summary fields: n_nodes, n_steps, end_time_s, drifts, energy error, final energies.
  nlohmann::json summary_fields() const;

 private:
  void record_row(const SolidState<dim>& s);
  const Scene& scene_;
  const NodeSet<dim>& nodes_;
  const parallel::OutputPiece* piece_ = nullptr;  ///< set with more than one rank
  bool writes_history_ = true;
  std::vector<double> mass_;
  std::string dir_;
  std::size_t tip_;
  HistoryWriter history_;
  VtuSeries series_;
  std::vector<std::int32_t> cells_flat_;
  bool first_ = true;
  Eigen::Vector3d p0_, L0_, p_last_ = Eigen::Vector3d::Zero();
  double total_mass_ = 0.0;
  std::string supports_;  ///< "fixed nodes base", "the wall", ...; empty for a free body
  double p_scale_ = 0.0, L_scale_ = 0.0, e0_ = 0.0, k_max_ = 0.0;
  double e_floor_ = 0.0;  ///< smallest energy scale: 1e-12 M c^2 (see the constructor)
  double momentum_drift_ = 0.0, angular_drift_ = 0.0, energy_error_ = 0.0, last_energy_ = 0.0, last_kinetic_ = 0.0;
  double max_abs_energy_dev_ = 0.0;
  double k0_ = 0.0, axis_x_ = 0.0, axis_z_ = 0.0;
  double length_ = 0.0, impact_radius_ = 0.0, max_eps_ = 0.0, dissipation_ = 0.0;
  double contact_radius_ = 0.0, lift_ = 0.0;
  bool wall_ = false;
  Eigen::Vector3d wall_p_ = Eigen::Vector3d::Zero(), wall_n_ = Eigen::Vector3d::UnitY();
  long last_step_ = 0;
  double last_time_ = 0.0;
  mms::Errors mms_errors_;  ///< at the last row (manufactured runs)
};

/// p - p0 - M g t [N s]: the impulse of the supports' reactions on a body of mass M whose momentum went
/// from p0 to p in time t under gravity g (the header; also the fluid's walls, sph/fluid/fluid_output.h).
Eigen::Vector3d support_reaction_impulse(const Eigen::Vector3d& p, const Eigen::Vector3d& p0, double mass,
                                         double time, const std::array<double, 3>& gravity);
/// The run summary's momentum figure, shared by the solid and the fluid recorders: `free_report` (the
/// drifts) for a body without supports; for one held by `supports` (non-empty: "fixed nodes base", "the
/// tank walls", ...) "support reaction impulse |p(t) - p(0) - M g t| = 1.23e+02 N s (<supports>;
/// momentum is not conserved)", which is not an error (issue 15 item 6).
std::string momentum_report(const std::string& supports, const Eigen::Vector3d& impulse,
                            const std::string& free_report);

/// Merges `entry` under key `solver` into out_dir/summary.json (atomic read-modify-write), with the
/// key `build` (io/build_info.h) added when the entry has none.
void update_summary(const std::string& out_dir, const std::string& solver, const nlohmann::json& entry);

/// Writes the resolved case next to the outputs.
void write_resolved_case(const std::string& out_dir, const Scene& scene);

}  // namespace sphfem::io
