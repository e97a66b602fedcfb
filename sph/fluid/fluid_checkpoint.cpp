// Checkpoint state of the fluid solver, its neighbour list and its recorder (issue 15 item 4),
// kept apart from the passes. The particles are stored in their current order (the Morton
// reordering permutes every per-particle array, so all of them are stored, not rebuilt), with
// the list rows built for that order and the positions at that build (x_build_), so the restart
// rebuilds and reorders on exactly the steps the uninterrupted run does.
#include "io/checkpoint.h"
#include "sph/fluid/fluid_output.h"
#include "sph/fluid/fluid_solver.h"
#include "sph/fluid/neighbour_list.h"

namespace sphfem::sph::fluid {

template <int dim>
void NeighbourList<dim>::checkpoint(io::StateArchive& ar)
{
  ar.field("list.offset", rows_.offset);
  ar.field("list.index", rows_.index);
  ar.field("list.radius", radius_);
  ar.field("list.builds", builds_);
}

template <int dim>
void FluidSolver<dim>::checkpoint(io::StateArchive& ar)
{
  ar.sized_field("fluid.x", x);
  ar.sized_field("fluid.v", v);
  ar.sized_field("fluid.acc", acc);
  ar.sized_field("fluid.mass", mass);
  ar.sized_field("fluid.rho", rho);
  ar.sized_field("fluid.pressure", pressure);
  ar.sized_field("fluid.h", h);
  ar.sized_field("fluid.id", id);
  ar.sized_field("fluid.x_build", x_build_);
  ar.sized_field("fluid.shift", shift_);
  ar.sized_field("fluid.q", q_);
  ar.sized_field("fluid.omega", omega_);
  ar.sized_field("fluid.rho_h", rho_h_);
  ar.sized_field("fluid.stress_l", stress_l_);
  ar.sized_field("fluid.grad_v", grad_v_);
  ar.sized_field("fluid.wall_normal", wall_normal_);
  ar.sized_field("fluid.wall_distance", wall_distance_);
  double scalars[] = {time_, max_disp2_, internal_energy_, dissipated_, viscous_power_, damping_power_};
  std::vector<double> values(std::begin(scalars), std::end(scalars));
  ar.sized_field("fluid.scalars", values);
  long counters[] = {step_count_, steps_since_reorder_, static_cast<long>(reorders_)};
  std::vector<long> counts(std::begin(counters), std::end(counters));
  ar.sized_field("fluid.counters", counts);
  ar.field("fluid.bad_particle", bad_particle_);
  list_.checkpoint(ar);
  if (ar.saving()) return;
  time_ = values[0];
  max_disp2_ = values[1];
  internal_energy_ = values[2];
  dissipated_ = values[3];
  viscous_power_ = values[4];
  damping_power_ = values[5];
  step_count_ = counts[0];
  steps_since_reorder_ = counts[1];
  reorders_ = static_cast<std::size_t>(counts[2]);
}

template <int dim>
void FluidRecorder<dim>::checkpoint(io::StateArchive& ar)
{
  history_.checkpoint(ar);
  series_.checkpoint(ar);
  ar.field("recorder.first", first_);
  ar.field("recorder.p0", p0_);
  double* scalars[] = {&p_scale_,      &e0_,          &g0_,          &k_max_,         &g_dev_max_,
                       &max_dev_,      &e_floor_,     &momentum_drift_, &energy_error_, &last_energy_,
                       &last_kinetic_, &max_density_ratio_, &max_penetration_};
  std::vector<double> values;
  for (double* d : scalars) values.push_back(*d);
  ar.sized_field("recorder.scalars", values);
  for (std::size_t i = 0; i < values.size(); ++i) *scalars[i] = values[i];
  ar.field("recorder.max_outside", max_outside_);
  ar.field("recorder.times", times_);
  ar.field("recorder.amplitudes", amplitudes_);
  std::string snapshots = snapshots_.dump();
  ar.field("recorder.snapshots", snapshots);
  if (ar.saving()) return;
  snapshots_ = nlohmann::json::parse(snapshots);
  history_.flush();
}

template void NeighbourList<2>::checkpoint(io::StateArchive&);
template void NeighbourList<3>::checkpoint(io::StateArchive&);
template void FluidSolver<2>::checkpoint(io::StateArchive&);
template void FluidSolver<3>::checkpoint(io::StateArchive&);
template void FluidRecorder<2>::checkpoint(io::StateArchive&);
template void FluidRecorder<3>::checkpoint(io::StateArchive&);

}  // namespace sphfem::sph::fluid
