// ExplicitSolid::checkpoint (issue 15 item 4), kept apart from the solver's passes; included at the
// end of explicit_solid_impl.h so the explicit instantiations in explicit_solid_{2d,3d}.cpp hold it.
// What a step carries to the next: x, v, acc (the first half kick), f_int, the Gauss-point history
// (both buffers), the strain energy of the last pass (written at outputs), the accumulated plastic
// dissipation, the wall projection count, the time and the element flagged by the last pass.
//
// Under MPI (issue 14 item 3) rank 0 writes the same file after gather_checkpoint_state() put the
// other ranks' nodes and cells into its arrays; the strain energy of the last pass, the plastic
// dissipation and the wall projections, accumulated per rank, are stored as totals and shares in
// rank order (io::archive_rank_shares), so a restart on the rank count that wrote it continues each
// rank's share (bitwise the uninterrupted run) and one on another count gives the totals to rank 0.
#pragma once

#include "fem_reference/explicit_solid.h"
#include "io/run_checkpoint.h"
#include "parallel/state_gather.h"

namespace sphfem::fem {

template <int dim, class Law>
void ExplicitSolid<dim, Law>::checkpoint(io::StateArchive& ar)
{
  io::archive_solid_motion<Law::has_history>(ar, "fem", x, v, acc, history_, history_new_);
  ar.sized_field("fem.f_int", f_int);
  const int rank = parallel::rank(), ranks = parallel::size();
  io::archive_rank_shares(ar, "fem.strain_energy", dist_ ? strain_energy_shares_ : std::vector<double>{strain_energy_},
                          strain_energy_, rank, ranks);
  io::archive_rank_shares(ar, "fem.plastic_dissipation",
                          dist_ ? dissipation_shares_ : std::vector<double>{plastic_dissipation_}, plastic_dissipation_,
                          rank, ranks);
  io::archive_rank_shares(ar, "fem.wall_projections", dist_ ? projection_shares_ : std::vector<long>{wall_projections_},
                          wall_projections_, rank, ranks);
  ar.field("fem.time", time_);
  ar.field("fem.bad_element", bad_element_);
  ar.field("fem.wave_rate_max", wave_rate_max_);  // the next step's stable step (current_stable_dt)
}

template <int dim, class Law>
void ExplicitSolid<dim, Law>::gather_checkpoint_state()
{
  const std::vector<std::int32_t>& owned = dist_->owned_nodes;
  for (auto* field : {&x, &v, &acc, &f_int}) parallel::gather_records_to_root(owned, *field);
  if constexpr (Law::has_history) {
    parallel::gather_records_to_root(dist_->kept_cells, history_, nq);
    parallel::gather_records_to_root(dist_->kept_cells, history_new_, nq);
  }
  strain_energy_shares_ = parallel::gather_shares(strain_energy_);
  dissipation_shares_ = parallel::gather_shares(plastic_dissipation_);
  projection_shares_ = parallel::gather_shares(wall_projections_);
}

}  // namespace sphfem::fem
