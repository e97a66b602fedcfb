// FluidSolver::run and run_sph_fluid: the time loop, outputs, runaway detection and summary.
#include <chrono>
#include <cmath>
#include <ctime>

#include <fmt/format.h>
#include <omp.h>

#include "cases/run_loop.h"
#include "io/atomic_file.h"
#include "io/run_checkpoint.h"
#include "io/run_info.h"
#include "io/solid_recorder.h"
#include "sph/fluid/fluid_analysis.h"
#include "sph/fluid/fluid_output.h"
#include "sph/fluid/fluid_solver.h"

namespace sphfem::sph::fluid {

template <int dim>
nlohmann::json FluidSolver<dim>::run(const RunOptions& opt)
{
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  const std::size_t n = x.size();
  io::make_directories(opt.out_dir);
  FluidRecorder<dim> rec(opt.out_dir, *this);

  // Outputs on whole steps (cases/run_loop.h): dt = interval / ceil(interval / dt_max).
  auto sched = StepSchedule::make(dt_, scene_.output.interval, scene_.time.end, opt.max_steps);
  const double dt = sched.dt;
  const long per_output = sched.per_output;
  const long per_frame =
      per_output * std::max(1L, std::lround(scene_.output.vtu_interval > 0 ? scene_.output.vtu_interval /
                                                                                 scene_.output.interval
                                                                           : 1.0));
  const long n_snap = scene_.fluid.snapshots;
  auto snapshot_due = [&](long step) {
    if (n_snap <= 0) return false;
    const long total = static_cast<long>(std::ceil(scene_.time.end / dt - 1e-9));
    for (long i = 0; i <= n_snap; ++i)
      if (step == std::lround(static_cast<double>(total) * i / n_snap)) return true;
    return false;
  };

  if (!opt.quiet) {
    fmt::print("sph: fluid, {} particles ({} fluid, {} boundary in {} layers), {:.1f} neighbours per particle "
               "(h = {:.4g} m, {} kernel, {} h), rho0 = {} kg/m^3, c0 = {:.4g} m/s, mu = {} Pa s\n",
               n, n_fluid_, n - n_fluid_, n > n_fluid_ ? static_cast<int>(std::ceil(2.0 * h0_ / spacing_ - 1e-9)) : 0,
               mean_neighbours(), h0_, scene_.sph.kernel, scene_.fluid.smoothing, eos_.rest_density(),
               eos_.sound_speed(), viscosity_.dynamic_viscosity());
    fmt::print("sph: dt = {:.4e} s (Eq. 13 limits: acoustic {:.3e} s at Courant {}, viscous {:.3e} s, body force "
               "{:.3e} s), {} steps, {} threads\n",
               dt, limits_.acoustic, scene_.time.courant, limits_.viscous, limits_.body_force, sched.n_steps,
               omp_get_max_threads());
    fmt::print("sph: passes: {}\n", fmt::join(passes_, " -> "));
  }
  const auto t_setup = clock::now();
  const std::size_t builds0 = list_.builds();  // the constructor's: the same on a restart
  // State: initial, or restored from the checkpoint (--restart, io/run_checkpoint.h).
  const io::RunCheckpoints checkpoints(
      opt, scene_, "sph", sched, io::solver_and_recorder(*this, rec),
      [&] {
        rec.record(true);
        if (snapshot_due(0)) rec.snapshot();
      });

  const LoopResult loop = run_step_loop(
      sched, rec, opt, scene_.output.progress_every, /*variable=*/false,
      [&](long, double, double step_dt) { step(step_dt); },
      [&](long k, double, bool last_frame) {
        rec.record(k % per_frame == 0 || last_frame);
        if (snapshot_due(k)) rec.snapshot();
      },
      [&](long k, double, const LoopResult& r) {
        fmt::print("sph: step {:>8}/{} t = {:.5e} s  E = {:.6e} J  K = {:.4e} J  |v|max = {:.3g} m/s  "
                   "{:.1f} ns/particle-step\n",
                   k, sched.n_steps, time_, rec.last_total_energy(), rec.last_kinetic_energy(), max_speed(),
                   r.ns_per(n));
      },
      [&] { return dt_; }, checkpoints.hooks());
  rec.flush();
  const double wall = std::chrono::duration<double>(clock::now() - t_start).count();
  nlohmann::json j = rec.summary_fields();
  j["solver"] = "sph";
  add_loop_fields(j, loop, wall, std::chrono::duration<double>(t_setup - t_start).count());
  j["ns_per_particle_step"] = loop.ns_per(n);
  j["ns_per_fluid_particle_step"] = loop.ns_per(n_fluid_);
  // Process CPU time of the steps (all threads): on a shared machine wall-clock timings include the
  // time other processes held the cores; cpu / threads is the wall time the steps take on idle cores.
  j["cpu_ns_per_particle_step"] = loop.cpu_ns_per(n);
  j["dt_limits_s"] = {{"acoustic", limits_.acoustic},
                      {"viscous", std::isfinite(limits_.viscous) ? limits_.viscous : -1.0},
                      {"body_force", std::isfinite(limits_.body_force) ? limits_.body_force : -1.0}};
  j["sound_speed_m_s"] = eos_.sound_speed();
  j["bulk_modulus_Pa"] = eos_.bulk_modulus();
  j["neighbours_mean"] = mean_neighbours();
  j["neighbour_list_builds"] = list_.builds() - builds0;
  j["reorders"] = reorders_;
  j["smoothing_length_m"] = h0_;
  j["smoothing"] = scene_.fluid.smoothing;
  j["kernel"] = scene_.sph.kernel;
  j["passes"] = passes_;
  j["bytes_per_particle"] = bytes_per_particle();
  io::finish_run(opt, "sph", j, loop, wall,
                 fmt::format("{:.1f} ns/particle-step ({:.1f} ns CPU), {} list builds, energy error {:.3e}, {}, {} "
                             "particles outside the tank",
                             loop.ns_per(n), loop.cpu_ns_per(n), list_.builds() - builds0, rec.energy_error(),
                             rec.momentum_report(), rec.max_outside()));
  return j;
}

template <int dim>
nlohmann::json run_sph_fluid(const Scene& scene, const RunOptions& options)
{
  FluidSolver<dim> solver(scene);
  return solver.run(options);
}

template nlohmann::json FluidSolver<2>::run(const RunOptions&);
template nlohmann::json FluidSolver<3>::run(const RunOptions&);
template nlohmann::json run_sph_fluid<2>(const Scene&, const RunOptions&);
template nlohmann::json run_sph_fluid<3>(const Scene&, const RunOptions&);

}  // namespace sphfem::sph::fluid
