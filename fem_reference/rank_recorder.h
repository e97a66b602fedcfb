// io::SolidRecorder seen from every rank of a partitioned FE run (issue 14 item 3): rank 0 owns the
// recorder and writes history.csv, the VTU frames and the summary from the gathered nodal state,
// exactly as a serial run does; every other rank holds the energy diagnostics the step loop reads
// (the blow-up check, progress lines), broadcast from rank 0 after each output, so that all ranks
// take the same decisions. On one rank it is the recorder itself (no communication).
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "fem_reference/fem_mpi.h"
#include "io/solid_recorder.h"

namespace sphfem::fem {

template <int dim>
class RankRecorder {
 public:
  RankRecorder(bool distributed, const std::string& out_dir, const std::string& solver, const Scene& scene,
               const NodeSet<dim>& nodes, const std::vector<double>& mass)
      : distributed_(distributed)
  {
    if (!distributed || parallel::rank() == 0) rec_.emplace(out_dir, solver, scene, nodes, mass);
    share();
  }
  /// Rank 0 records (the state's arrays hold every node there); every rank then has the energies.
  void record(const io::SolidState<dim>& s, bool frame, bool last_frame = false)
  {
    if (rec_) rec_->record(s, frame, last_frame);
    share();
  }
  void flush() const
  {
    if (rec_) rec_->flush();
  }
  /// Rank 0 saves (the only rank that saves) and restores its recorder; a restore then shares the
  /// restored energies with every rank (every rank restores, so this collective is matched).
  void checkpoint(io::StateArchive& ar)
  {
    if (rec_) rec_->checkpoint(ar);
    if (!ar.saving()) share();
  }
  bool writes() const { return rec_.has_value(); }
  nlohmann::json summary_fields() const { return rec_ ? rec_->summary_fields() : nlohmann::json::object(); }
  std::string momentum_report() const { return rec_ ? rec_->momentum_report() : std::string(); }
  double energy_error() const { return e_[0]; }
  double initial_energy() const { return e_[1]; }
  double last_total_energy() const { return e_[2]; }
  double last_kinetic_energy() const { return e_[3]; }

 private:
  void share()
  {
    if (rec_) e_[0] = rec_->energy_error(), e_[1] = rec_->initial_energy(), e_[2] = rec_->last_total_energy(),
              e_[3] = rec_->last_kinetic_energy();
    if (distributed_) broadcast_from_root(e_, 4);
  }
  bool distributed_;
  std::optional<io::SolidRecorder<dim>> rec_;
  double e_[4] = {0.0, 0.0, 0.0, 0.0};
};

}  // namespace sphfem::fem
