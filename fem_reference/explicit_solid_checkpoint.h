// ExplicitSolid::checkpoint (issue 15 item 4), kept apart from the solver's passes; included at the
// end of explicit_solid_impl.h so the explicit instantiations in explicit_solid_{2d,3d}.cpp hold it.
// What a step carries to the next: x, v, acc (the first half kick), f_int, the Gauss-point history
// (both buffers), the strain energy of the last pass (written at outputs), the accumulated plastic
// dissipation, the wall projection count, the time and the element flagged by the last pass.
#pragma once

#include "fem_reference/explicit_solid.h"
#include "io/run_checkpoint.h"

namespace sphfem::fem {

template <int dim, class Law>
void ExplicitSolid<dim, Law>::checkpoint(io::StateArchive& ar)
{
  io::archive_solid_motion<Law::has_history>(ar, "fem", x, v, acc, history_, history_new_);
  ar.sized_field("fem.f_int", f_int);
  ar.field("fem.strain_energy", strain_energy_);
  ar.field("fem.plastic_dissipation", plastic_dissipation_);
  ar.field("fem.wall_projections", wall_projections_);
  ar.field("fem.time", time_);
  ar.field("fem.bad_element", bad_element_);
  ar.field("fem.wave_rate_max", wave_rate_max_);  // the next step's stable step (current_stable_dt)
}

}  // namespace sphfem::fem
