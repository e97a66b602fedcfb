// TotalLagrangianSolid::checkpoint (issue 15 item 4), kept apart from the solver's passes.
// What a step carries to the next: x, v, acc (the first half kick uses the previous step's a),
// F and P, Q (output and the next gather), the J2 history (both buffers: the pass writes the
// updated one from the committed one), the accumulated plastic dissipation, the time and the
// particle flagged by the last pass. Everything else is rebuilt from the case by the constructor.
#include "io/run_checkpoint.h"
#include "sph/total_lagrangian.h"

namespace sphfem::sph {

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::checkpoint(io::StateArchive& ar)
{
  io::archive_solid_motion<Law::has_history>(ar, "sph", x, v, acc, history_, history_new_);
  ar.sized_field("sph.F", F);
  ar.sized_field("sph.P", P);
  ar.sized_field("sph.Q", Q);
  ar.field("sph.plastic_dissipation", plastic_dissipation_);
  ar.field("sph.time", time_);
  ar.field("sph.bad_particle", bad_particle_);
  ar.field("sph.lagrangian_modulus_max", lagrangian_modulus_max_);  // the next step's stable step (sph/stable_step.h)
}

template void TotalLagrangianSolid<2, materials::NeoHookean>::checkpoint(io::StateArchive&);
template void TotalLagrangianSolid<3, materials::NeoHookean>::checkpoint(io::StateArchive&);
template void TotalLagrangianSolid<2, materials::J2Plasticity>::checkpoint(io::StateArchive&);
template void TotalLagrangianSolid<3, materials::J2Plasticity>::checkpoint(io::StateArchive&);

}  // namespace sphfem::sph
