// Where the stable step is set: the particle (TL-SPH) or element (FE reference) whose rate sets the
// stable step of the final state, written as summary.json's `step_limit` by both solid solvers
// (docs/outputs.md; docs/method.md, "Time step"). Explicit FE codes print the same table (the
// elements with the smallest step, e.g. LS-DYNA's d3hsp): it tells a user whether a run's step is set
// by the physics (a compressed impact face) or by the discretisation (a surface weight, a sliver).
//
// Each solver's step is one max-reduction of a rate over its particles / elements (sph/stable_step.h:
// w_a rho0 c_L,a^2 [Pa]; fem_reference/explicit_solid.h: max_q M_tau,q / l_e^2 [Pa/m^2]); the step
// keeps only the max, so the argmax is found again from the committed state after the last step,
// once per run. Under MPI `select_global` picks it across ranks (the largest rate, ties to the lowest
// index, as the serial loop's strict `>` does) and sends the winner's numbers to every rank: the same
// record as the serial run, since min / max reductions are exact in any order.
#pragma once

#include <array>
#include <limits>

#include "parallel/collectives.h"

namespace sphfem::io {

struct StepLimit {
  double rate = -std::numeric_limits<double>::infinity();  ///< the reduced quantity (solver's unit)
  long index = -1;                 ///< particle (node order) or node-set cell
  std::array<double, 3> X{};       ///< its reference position (SPH) / reference centroid (FE) [m]
  double weight = 1.0;             ///< SPH operator weight w_a (sph/stable_step.h); FE 1
  double stretch_min = 1.0;        ///< smallest principal stretch, 1 / sqrt(lambda_max(C^-1)) bound (SPH)
  double wave_speed = 0.0;         ///< SPH: Lagrangian c_L; FE: the spatial c_e [m/s]
  double length = 0.0;             ///< SPH: h0; FE: the current l_e = v_e / A_e,max [m]
  double stable_dt = 0.0;          ///< the stable step this record gives [s]

  /// Keeps the larger rate (ties: the lower index), for the loop over particles / elements.
  void consider(const StepLimit& o)
  {
    if (o.rate > rate || (o.rate == rate && o.index >= 0 && (index < 0 || o.index < index))) *this = o;
  }
};

/// The record of the largest rate over all ranks, on every rank (collective; identity when serial).
inline StepLimit select_global(const StepLimit& local)
{
  if (!parallel::active()) return local;
  const double best = parallel::max(local.rate);
  const double mine = local.rate == best && local.index >= 0 ? static_cast<double>(local.index) : -1.0;
  const double lowest = -parallel::max(mine >= 0.0 ? -mine : -std::numeric_limits<double>::infinity());
  const int root = static_cast<int>(
      parallel::max(mine >= 0.0 && mine == lowest ? static_cast<double>(parallel::rank()) : -1.0));
  if (root < 0) return StepLimit{};  // no finite rate on any rank (an unstable end): no record anywhere
  double v[10] = {local.rate, static_cast<double>(local.index), local.X[0], local.X[1], local.X[2],
                  local.weight, local.stretch_min, local.wave_speed, local.length, local.stable_dt};
  parallel::broadcast_in_place(v, 10, root);
  StepLimit g;
  g.rate = v[0];
  g.index = static_cast<long>(v[1]);
  g.X = {v[2], v[3], v[4]};
  g.weight = v[5];
  g.stretch_min = v[6];
  g.wave_speed = v[7];
  g.length = v[8];
  g.stable_dt = v[9];
  return g;
}

}  // namespace sphfem::io
