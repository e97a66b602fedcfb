// TotalLagrangianSolid::checkpoint (issue 15 item 4), kept apart from the solver's passes.
// What a step carries to the next: x, v, acc (the first half kick uses the previous step's a),
// F and P, Q (output and the next gather), the J2 history (both buffers: the pass writes the
// updated one from the committed one), the accumulated plastic dissipation, the time, the
// particle flagged by the last pass and the step rule's state (the stable step's modulus, the
// strain-increment bound's stretch memory and rates). Everything else is rebuilt from the case.
//
// Under MPI (issue 14 item 3) rank 0 writes the same file after gather_checkpoint_state() put the
// other ranks' rows into its arrays; the plastic dissipation, accumulated per rank over its own
// rows, is stored as the total and the shares in rank order (io::archive_rank_shares), and the
// meta section records the rank count. A restart reads the file on every rank: each rank's arrays
// are then whole and current, its owned rows step on, and on the same rank count each rank takes
// back its share, so the restarted run is bitwise the uninterrupted one. On another rank count
// (the halo and partition are rebuilt from the case) the state is the same, and the dissipation
// total goes to rank 0: its later sums differ from the uninterrupted run's by rounding only.
#include "io/run_checkpoint.h"
#include "parallel/halo.h"
#include "parallel/state_gather.h"
#include "sph/total_lagrangian.h"

namespace sphfem::sph {

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::checkpoint(io::StateArchive& ar)
{
  io::archive_solid_motion<Law::has_history>(ar, "sph", x, v, acc, history_, history_new_);
  ar.sized_field("sph.F", F);
  ar.sized_field("sph.P", P);
  ar.sized_field("sph.Q", Q);
  const std::vector<double> shares = halo_ ? dissipation_shares_ : std::vector<double>{plastic_dissipation_};
  io::archive_rank_shares(ar, "sph.plastic_dissipation", shares, plastic_dissipation_, parallel::rank(),
                          parallel::size());
  ar.field("sph.time", time_);
  ar.field("sph.bad_particle", bad_particle_);
  ar.field("sph.lagrangian_modulus_max", lagrangian_modulus_max_);  // the next step's stable step (sph/stable_step.h)
  // The strain-increment bound of the next step (sph/stable_step.h) and the stretch memory it
  // compares the next state with (lambda_max(C^-1) of the committed F as the stress pass computed
  // it: stored, not recomputed, so that a restart does not depend on how another caller of the
  // bound rounds).
  ar.sized_field("sph.stretch_memory", stretch_memory_);
  ar.field("sph.strain_increment_max", strain_increment_max_);
  ar.field("sph.last_step", last_dt_);
  ar.field("sph.contact_rate", contact_rate_);
  ar.field("sph.strain_bound_steps", strain_bound_steps_);  // summary.json steps_set_by_strain_increment
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::gather_checkpoint_state()
{
  gather_to_root();  // x, v, F, the history (what the outputs gather)
  const std::vector<std::int32_t>& owned = halo_->owned();
  parallel::gather_records_to_root(owned, acc);
  parallel::gather_records_to_root(owned, P);
  parallel::gather_records_to_root(owned, Q);
  parallel::gather_records_to_root(owned, stretch_memory_);
  if constexpr (Law::has_history) parallel::gather_records_to_root(owned, history_new_);
  dissipation_shares_ = parallel::gather_shares(plastic_dissipation_);
}

template void TotalLagrangianSolid<2, materials::NeoHookean>::gather_checkpoint_state();
template void TotalLagrangianSolid<3, materials::NeoHookean>::gather_checkpoint_state();
template void TotalLagrangianSolid<2, materials::J2Plasticity>::gather_checkpoint_state();
template void TotalLagrangianSolid<3, materials::J2Plasticity>::gather_checkpoint_state();
template void TotalLagrangianSolid<2, materials::NeoHookean>::checkpoint(io::StateArchive&);
template void TotalLagrangianSolid<3, materials::NeoHookean>::checkpoint(io::StateArchive&);
template void TotalLagrangianSolid<2, materials::J2Plasticity>::checkpoint(io::StateArchive&);
template void TotalLagrangianSolid<3, materials::J2Plasticity>::checkpoint(io::StateArchive&);

}  // namespace sphfem::sph
