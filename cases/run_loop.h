// The explicit run driver shared by every solver (SPH solid, SPH fluid, FE reference): the step
// schedule, the step loop with its timings, output at the output steps, the energy blow-up check
// (issue 7, runaway detection), progress lines and the timing fields of summary.json. Each solver
// supplies its step, its output and its progress line; what happens between them is the same.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <omp.h>

#include "cases/run_control.h"

namespace sphfem {

/// Relative departure of the total energy (the recorder's energy_error()) that stops a run as
/// unstable. A stable explicit run stays orders of magnitude below (energy errors 1e-4..1e-2).
constexpr double kEnergyBlowUp = 0.5;

/// CPU time of the process, all threads [s]: the steps' cost on a shared machine.
inline double process_cpu_seconds()
{
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Steps of a run. The stable step is shortened so that outputs land on whole steps:
/// dt = interval / ceil(interval / dt_stable) <= dt_stable.
struct StepSchedule {
  double dt = 0.0;
  long per_output = 1;  ///< steps between history rows
  long n_steps = 0;

  static StepSchedule make(double dt_stable, double output_interval, double end_time, long max_steps)
  {
    StepSchedule s;
    s.per_output = std::max(1L, static_cast<long>(std::ceil(output_interval / dt_stable - 1e-9)));
    s.dt = output_interval / static_cast<double>(s.per_output);
    s.n_steps = static_cast<long>(std::ceil(end_time / s.dt - 1e-9));
    if (max_steps >= 0) s.n_steps = std::min(s.n_steps, max_steps);
    return s;
  }
  bool output_step(long k) const { return k % per_output == 0 || k == n_steps; }
};

/// What the loop did and how long it took.
struct LoopResult {
  std::string status = "completed";  ///< or "unstable"
  std::string message;               ///< the InstabilityError's message when unstable
  long steps_done = 0;
  double step_s = 0.0;      ///< wall time in the steps
  double step_cpu_s = 0.0;  ///< process CPU time in the steps (all threads)
  double output_s = 0.0;    ///< wall time in the outputs

  /// Step wall time per unit (node, particle, element) and step [ns].
  double ns_per(std::size_t units) const
  {
    return 1e9 * step_s / (static_cast<double>(units) * static_cast<double>(std::max(1L, steps_done)));
  }
  double cpu_ns_per(std::size_t units) const
  {
    return 1e9 * step_cpu_s / (static_cast<double>(units) * static_cast<double>(std::max(1L, steps_done)));
  }
};

/// Runs steps 1..n_steps. `step(k)` advances from (k-1) dt to k dt and checks the state (throws
/// InstabilityError naming step, time, particle/element and quantity); `output(k)` records the
/// output rows at output steps; `progress(k, result)` prints a line every `progress_every` steps
/// unless quiet. The recorder supplies energy_error(), last_total_energy() and initial_energy().
/// An instability ends the loop with status "unstable": the outputs recorded so far stay.
template <class Recorder, class StepFn, class OutputFn, class ProgressFn>
LoopResult run_step_loop(const StepSchedule& sched, const Recorder& rec, const RunOptions& opt, long progress_every,
                         StepFn&& step, OutputFn&& output, ProgressFn&& progress)
{
  using clock = std::chrono::steady_clock;
  LoopResult r;
  try {
    for (long k = 1; k <= sched.n_steps; ++k) {
      const auto t0 = clock::now();
      const double c0 = process_cpu_seconds();
      step(k);
      r.step_s += std::chrono::duration<double>(clock::now() - t0).count();
      r.step_cpu_s += process_cpu_seconds() - c0;
      r.steps_done = k;
      if (sched.output_step(k)) {
        const auto t1 = clock::now();
        output(k);
        r.output_s += std::chrono::duration<double>(clock::now() - t1).count();
        if (rec.energy_error() > kEnergyBlowUp)
          throw InstabilityError(fmt::format("unstable at step {} (t = {:.6e} s): total energy {:.6e} J departs "
                                             "from the initial {:.6e} J by {:.0f} % of its scale (bound {:.0f} %)",
                                             k, k * sched.dt, rec.last_total_energy(), rec.initial_energy(),
                                             100 * rec.energy_error(), 100 * kEnergyBlowUp));
      }
      if (!opt.quiet && (k % progress_every == 0 || k == sched.n_steps)) progress(k, r);
    }
  } catch (const InstabilityError& e) {
    r.status = "unstable";
    r.message = e.what();
  }
  return r;
}

/// The summary.json fields every solver writes about its loop (docs/outputs.md).
inline void add_loop_fields(nlohmann::json& j, const LoopResult& r, const StepSchedule& sched, double wall_s,
                            double setup_s)
{
  j["status"] = r.status;
  if (!r.message.empty()) j["error"] = r.message;
  j["wall_s"] = wall_s;
  j["setup_s"] = setup_s;
  j["step_s"] = r.step_s;
  j["step_cpu_s"] = r.step_cpu_s;
  j["output_s"] = r.output_s;
  j["threads"] = omp_get_max_threads();
  j["dt_s"] = sched.dt;
}

}  // namespace sphfem
