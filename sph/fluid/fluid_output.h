// Outputs of a fluid run (issue 6, item 6), the same layout as the solids (docs/outputs.md):
//   DIR/sph/history.csv        one row per output time, units in the column names:
//                              energies (kinetic, internal sum m pi(rho), gravity potential Eq. 6 with
//                              periodic wraps undone, dissipated = work of viscous and damping forces,
//                              total), momentum, largest speed and density ratio, particles that leaked
//                              (deeper behind a wall than its first boundary layer), and the case columns (surge front; Poiseuille centreline
//                              and profile error; Taylor-Green amplitude and its analytic value;
//                              hydrostatic error).
//   DIR/sph/frames/sph.pvd     VTU frames of all particles in id order (fluid first, then boundary):
//                              density, pressure, velocity (boundary: the no-slip ghost velocity of
//                              viscous runs, else 0), kind (0 fluid, 1 boundary); node_id = particle id.
//   DIR/sph/snapshots/positions_NN.csv   fluid particle positions at analysis.snapshots times (dam breaks).
//   DIR/summary.json "sph"     see summary_fields().
// Conservation diagnostics as for solids: momentum_drift_rel = max_t |p(t) - p(0)| / sum_a m_a |v_a(0)|,
// support_reaction_impulse_N_s = p(t_end) - p(0) - M g t_end of the fluid (mass M) when it has walls or
// settling damping (io/solid_recorder.h: their impulse; momentum is not conserved there, and the run
// summary prints this instead of the drift), energy_error_rel = max_t |E(t) - E(0)| / max(|E(0)|, max_t K(t), max_t |P_g(t) - P_g(0)|).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "io/history.h"
#include "io/vtu_series.h"
#include "sph/fluid/fluid_solver.h"

namespace sphfem::sph::fluid {

template <int dim>
class FluidRecorder {
 public:
  FluidRecorder(const std::string& out_dir, const FluidSolver<dim>& solver);

  /// Appends a history row (and a VTU frame when `frame` and output.vtu are set).
  void record(bool frame);
  /// Writes DIR/sph/snapshots/positions_NN.csv of the fluid particles.
  void snapshot();
  void flush() const { history_.flush(); }
  /// Saves or restores the recorder (io/checkpoint.h; fluid_checkpoint.cpp); a restore rewrites
  /// history.csv and the .pvd to the rows and frames of the checkpoint.
  void checkpoint(io::StateArchive& ar);

  double momentum_drift() const { return momentum_drift_; }
  /// p(t) - p(0) - M g t of the fluid now [N s] (the walls' and the damping's impulse).
  Eigen::Vector3d support_reaction_impulse() const;
  /// The run summary's momentum figure (io::momentum_report): the drift without walls (periodic
  /// boxes), else the support reaction impulse naming the walls.
  std::string momentum_report() const;
  double energy_error() const { return energy_error_; }
  double initial_energy() const { return e0_; }
  double last_total_energy() const { return last_energy_; }
  double last_kinetic_energy() const { return last_kinetic_; }
  std::size_t max_outside() const { return max_outside_; }

  /// Common summary fields plus the case metric.
  nlohmann::json summary_fields() const;

 private:
  const FluidSolver<dim>& s_;
  std::string dir_;
  io::HistoryWriter history_;
  io::VtuSeries series_;
  std::string analysis_;
  std::string supports_;  ///< "the walls (boundary particles)", ...; empty without walls or damping
  bool first_ = true;
  Eigen::Vector3d p0_ = Eigen::Vector3d::Zero();
  double p_scale_ = 1.0, e0_ = 0.0, g0_ = 0.0, k_max_ = 0.0, g_dev_max_ = 0.0, max_dev_ = 0.0;
  double e_floor_ = 0.0;  ///< smallest energy scale, 1e-12 M c0^2 (see record())
  double momentum_drift_ = 0.0, energy_error_ = 0.0, last_energy_ = 0.0, last_kinetic_ = 0.0;
  double max_density_ratio_ = 0.0;
  std::size_t max_outside_ = 0;
  double max_penetration_ = 0.0;  ///< deepest wall penetration seen, in spacings
  std::vector<double> times_, amplitudes_;  ///< Taylor-Green mode amplitude
  nlohmann::json snapshots_ = nlohmann::json::array();
};

}  // namespace sphfem::sph::fluid
