// The figures of rank 0's recorder that every rank's run loop reads (issue 14 item 3).
//
// Under MPI only rank 0's recorder writes history rows (io::SolidRecorder writes history.csv and the
// summary from the x, v gathered there; every rank its frame piece), but the run loop
// (cases/run_loop.h) stops every rank on
// the recorder's energy blow-up check and prints its progress from the recorder's figures. This
// stands in for the recorder on every rank: after each output, rank 0's energy error, total,
// initial and kinetic energy are broadcast, so every rank takes the same decision at the same step.
#pragma once

#include "parallel/collectives.h"

namespace sphfem::parallel {

struct RootRecorderFigures {
  double values[4] = {0.0, 0.0, 0.0, 0.0};

  /// Collective: `rec` is rank 0's recorder (null on the other ranks).
  template <class Recorder>
  void update(const Recorder* rec)
  {
    if (rec) {
      values[0] = rec->energy_error();
      values[1] = rec->last_total_energy();
      values[2] = rec->initial_energy();
      values[3] = rec->last_kinetic_energy();
    }
    broadcast_in_place(values, 4, 0);
  }
  double energy_error() const { return values[0]; }
  double last_total_energy() const { return values[1]; }
  double initial_energy() const { return values[2]; }
  double last_kinetic_energy() const { return values[3]; }
};

}  // namespace sphfem::parallel
