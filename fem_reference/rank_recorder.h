// io::SolidRecorder seen from every rank of a partitioned FE run (issue 14 item 3): every rank holds a
// recorder and writes its piece of each VTU frame (parallel/output_piece.h); rank 0's alone writes
// history.csv and the summary, from x and v of every node gathered to it, exactly as a serial run
// does. Every other rank holds the energy diagnostics the step loop reads (the blow-up check,
// progress lines), broadcast from rank 0 after each output, so that all ranks take the same
// decisions. On one rank it is the recorder itself (no communication).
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
               const NodeSet<dim>& nodes, const std::vector<double>& mass, const parallel::OutputPiece* piece)
      : distributed_(distributed), rec_(out_dir, solver, scene, nodes, mass, piece)
  {
    share();
  }
  /// Collective: every rank writes its frame piece, rank 0 the row (the state's x and v hold every
  /// node there); every rank then has the energies.
  void record(const io::SolidState<dim>& s, bool frame, bool last_frame = false)
  {
    rec_.record(s, frame, last_frame);
    share();
  }
  void flush() const { rec_.flush(); }
  /// Saves (rank 0, the only rank that writes a checkpoint) or restores (every rank, from rank 0's
  /// recorder state, so every rank numbers its frame pieces alike) the recorder; a restore then
  /// shares the restored energies with every rank (every rank restores, so this collective is matched).
  void checkpoint(io::StateArchive& ar)
  {
    rec_.checkpoint(ar);
    if (!ar.saving()) share();
  }
  bool writes() const { return rec_.writes_history(); }
  nlohmann::json summary_fields() const { return writes() ? rec_.summary_fields() : nlohmann::json::object(); }
  std::string momentum_report() const { return writes() ? rec_.momentum_report() : std::string(); }
  double energy_error() const { return e_[0]; }
  double initial_energy() const { return e_[1]; }
  double last_total_energy() const { return e_[2]; }
  double last_kinetic_energy() const { return e_[3]; }

 private:
  void share()
  {
    if (writes())
      e_[0] = rec_.energy_error(), e_[1] = rec_.initial_energy(), e_[2] = rec_.last_total_energy(),
      e_[3] = rec_.last_kinetic_energy();
    if (distributed_) broadcast_from_root(e_, 4);
  }
  bool distributed_;
  io::SolidRecorder<dim> rec_;
  double e_[4] = {0.0, 0.0, 0.0, 0.0};
};

}  // namespace sphfem::fem
