// The explicit run driver shared by every solver (SPH solid, SPH fluid, FE reference): the step
// schedule, the step loop with its timings, output at the output steps, the energy blow-up check
// (issue 7, runaway detection), progress lines and the timing fields of summary.json. Each solver
// supplies its step, its output and its progress line; what happens between them is the same.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <functional>
#include <string>
#include <type_traits>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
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

/// What a checkpoint stores of the step-size controller (issue 15 item 4): with the rule below (a
/// stable step chosen per output interval), the current interval's dt and steps, and the step count
/// to time.end at that dt (before --max-steps). Everything else follows from the case.
struct StepControllerState {
  double dt = 0.0;
  long per_output = 1;
  long n_to_end = 0;
};

/// Steps of a run: output intervals of whole steps. The stable step is shortened so that outputs
/// land on whole steps, dt = interval / ceil(interval / dt_stable) <= dt_stable; with
/// time.adaptive the solver's current stable step is taken again at the start of every interval.
struct StepSchedule {
  double dt = 0.0;          ///< the current step
  double interval = 0.0;    ///< output.interval [s]
  double end_time = 0.0;    ///< time.end [s]
  long per_output = 1;      ///< steps per output interval (current)
  long n_steps = 0;         ///< steps to the end at the current dt (exact unless adaptive), at most max_steps
  long n_to_end = 0;        ///< the same before the max_steps cut
  long max_steps = -1;      ///< stop after this many steps (-1: none)
  /// The energy blow-up check (kEnergyBlowUp). Off for manufactured runs (scene.manufactured):
  /// the source does work on the body, so E(t) - E(0) is not an error there (the NaN and
  /// det F checks of the solvers' steps stay).
  bool energy_check = true;

  static StepSchedule make(double dt_stable, double output_interval, double end_time, long max_steps)
  {
    StepSchedule s;
    s.interval = output_interval;
    s.end_time = end_time;
    s.max_steps = max_steps;
    s.retime(dt_stable, 0.0, 0);
    return s;
  }
  /// New stable step at time t after `done` steps.
  void retime(double dt_stable, double t, long done)
  {
    per_output = std::max(1L, static_cast<long>(std::ceil(interval / dt_stable - 1e-9)));
    dt = interval / static_cast<double>(per_output);
    n_to_end = done + static_cast<long>(std::ceil((end_time - t) / dt - 1e-9));
    n_steps = max_steps >= 0 ? std::min(n_to_end, max_steps) : n_to_end;
  }
  StepControllerState controller() const { return {dt, per_output, n_to_end}; }
  /// Continues a checkpointed run (this schedule made from the same case; max_steps may differ).
  void restore(const StepControllerState& c)
  {
    dt = c.dt;
    per_output = c.per_output;
    n_to_end = c.n_to_end;
    n_steps = max_steps >= 0 ? std::min(n_to_end, max_steps) : n_to_end;
  }
};

/// Where the step loop stands after a step: what a checkpoint stores and a restart resumes from.
struct LoopPosition {
  long k = 0;                ///< steps done
  long interval = 1;         ///< output interval of the next step (1-based)
  long j = 0;                ///< steps of that interval done
  double t0_interval = 0.0;  ///< its start time [s]
  double time = 0.0;         ///< time reached [s]
  double dt_first = 0.0, dt_min = 0.0;  ///< LoopResult's, continued by the restart
};

/// Checkpoints of run_step_loop (issue 15 items 4, 5). A checkpoint is written after the step that
/// crosses a multiple of `interval` (simulated time), after the last step of a run cut short by
/// --max-steps (when interval > 0), and after the step during which SIGINT/SIGTERM arrived. It holds
/// the state after that step and its regular output, before the extra "last frame" of a stopped run,
/// so a restart writes exactly the rows and frames of the uninterrupted run.
struct LoopCheckpoints {
  double interval = 0.0;                          ///< [s]; 0: only on a signal
  std::function<void(const LoopPosition&)> save;  ///< null: never
  const LoopPosition* resume = nullptr;           ///< continue from here (solver state restored)
};

/// What the loop did and how long it took.
struct LoopResult {
  std::string status = "completed";  ///< or "unstable", "interrupted" (a signal)
  std::string message;               ///< the InstabilityError's message when unstable
  long steps_done = 0;
  double time = 0.0;        ///< time reached [s]
  double dt_first = 0.0;    ///< first step [s]
  double dt_min = 0.0;      ///< smallest step taken [s]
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

/// Runs the steps interval by interval. `step(k, t, dt)` advances step k to time t (from t - dt)
/// and checks the state (throws InstabilityError naming step, time, particle/element and
/// quantity); `output(k, t)` or `output(k, t, last_frame)` records the outputs at the end of every
/// interval and at the last step (last_frame: the run ends here); `progress(k, t, result)` prints a line every `progress_every` steps unless quiet;
/// `stable_dt()` is asked at the start of every interval when `adaptive`. The recorder supplies
/// energy_error(), last_total_energy() and initial_energy(). An instability ends the loop with
/// status "unstable": the outputs recorded so far stay. A signal flagged in opt.interrupt ends it
/// after the current step with status "interrupted" (checkpoint, then a last output).
template <class Recorder, class StepFn, class OutputFn, class ProgressFn, class StableDtFn>
LoopResult run_step_loop(StepSchedule& sched, const Recorder& rec, const RunOptions& opt, long progress_every,
                         bool adaptive, StepFn&& step, OutputFn&& output, ProgressFn&& progress,
                         StableDtFn&& stable_dt, const LoopCheckpoints& ck = {})
{
  using clock = std::chrono::steady_clock;
  LoopResult r;
  r.dt_first = r.dt_min = sched.dt;
  long k = 0, interval0 = 1, j0 = 0;
  double t0_interval = 0.0;
  if (ck.resume) {
    const LoopPosition& p = *ck.resume;
    k = r.steps_done = p.k;
    interval0 = p.interval;
    j0 = p.j;
    t0_interval = p.t0_interval;
    r.time = p.time;
    r.dt_first = p.dt_first;
    r.dt_min = p.dt_min;
  }
  auto checkpoint_index = [&](double t) {
    return ck.interval > 0.0 ? static_cast<long>(std::floor(t / ck.interval + 1e-9)) : 0L;
  };
  long last_checkpoint = checkpoint_index(r.time);
  auto timed_output = [&](long k_out, double t, bool last_frame) {
    const auto t1 = clock::now();
    if constexpr (std::is_invocable_v<OutputFn, long, double, bool>)
      output(k_out, t, last_frame);
    else
      output(k_out, t);
    r.output_s += std::chrono::duration<double>(clock::now() - t1).count();
    if (sched.energy_check && rec.energy_error() > kEnergyBlowUp)
      throw InstabilityError(fmt::format("unstable at step {} (t = {:.6e} s): total energy {:.6e} J departs "
                                         "from the initial {:.6e} J by {:.0f} % of its scale (bound {:.0f} %)",
                                         k_out, t, rec.last_total_energy(), rec.initial_energy(),
                                         100 * rec.energy_error(), 100 * kEnergyBlowUp));
  };
  try {
    for (long interval = interval0; k < sched.n_steps; ++interval) {
      const bool resumed_inside = interval == interval0 && j0 > 0;  // the restored schedule holds
      if (adaptive && interval > 1 && !resumed_inside) {
        sched.retime(stable_dt(), t0_interval, k);
        r.dt_min = std::min(r.dt_min, sched.dt);
      }
      for (long j = (resumed_inside ? j0 : 0) + 1; j <= sched.per_output && k < sched.n_steps; ++j) {
        ++k;
        // Interval ends land exactly on interval * output.interval.
        const double t = j == sched.per_output ? static_cast<double>(interval) * sched.interval
                                               : t0_interval + static_cast<double>(j) * sched.dt;
        const auto t0 = clock::now();
        const double c0 = process_cpu_seconds();
        step(k, t, sched.dt);
        r.step_s += std::chrono::duration<double>(clock::now() - t0).count();
        r.step_cpu_s += process_cpu_seconds() - c0;
        r.steps_done = k;
        r.time = t;
        const bool interval_end = j == sched.per_output, last = k == sched.n_steps;
        const bool cut = last && sched.n_steps < sched.n_to_end;  // --max-steps
        const int sig = opt.interrupt ? static_cast<int>(*opt.interrupt) : 0;
        const bool stop = sig != 0 && !last;
        const long index = checkpoint_index(t);
        const bool save = ck.save && (stop || (cut && ck.interval > 0.0) || index > last_checkpoint);
        // The regular output; at a cut or stop with a checkpoint it must be what the uninterrupted
        // run writes (the checkpoint holds it), so the frame a last step forces is left out there.
        if (interval_end || (last && !cut)) timed_output(k, t, last && !(save && (cut || stop)));
        if (save) {
          LoopPosition p{k, interval, j, t0_interval, t, r.dt_first, r.dt_min};
          if (interval_end)
            p = {k, interval + 1, 0, static_cast<double>(interval) * sched.interval, t, r.dt_first, r.dt_min};
          const auto t1 = clock::now();
          ck.save(p);
          r.output_s += std::chrono::duration<double>(clock::now() - t1).count();
          last_checkpoint = index;
        }
        if ((cut || stop) && !interval_end) timed_output(k, t, true);  // the last frame of a stopped run
        if (!opt.quiet && (k % progress_every == 0 || last || stop)) progress(k, t, r);
        if (stop) {
          r.status = "interrupted";
          r.message = fmt::format("interrupted by signal {} after step {} (t = {:.6e} s)", sig, k, t);
          return r;
        }
      }
      t0_interval = static_cast<double>(interval) * sched.interval;
    }
  } catch (const InstabilityError& e) {
    r.status = "unstable";
    r.message = e.what();
  }
  return r;
}

/// The solid solvers' progress line: "<label>: step k/n t dt E K ns/<unit>" (unit: particle-step,
/// element-step; `units` particles or elements).
template <class Recorder>
auto progress_line(const char* label, const char* unit, const StepSchedule& sched, const Recorder& rec,
                   std::size_t units)
{
  return [label, unit, units, &sched, &rec](long k, double t, const LoopResult& r) {
    fmt::print("{}: step {:>8}/{} t = {:.5e} s  dt = {:.3e} s  E = {:.6e} J  K = {:.4e} J  {:.1f} ns/{}\n", label, k,
               sched.n_steps, t, sched.dt, rec.last_total_energy(), rec.last_kinetic_energy(), r.ns_per(units), unit);
  };
}

/// The solid solvers' loop: `solver.advance(k, t, dt)` (a step and its state check),
/// `solver.current_stable_dt()` for time.adaptive, the scene's progress cadence.
template <class Solver, class Recorder, class OutputFn>
LoopResult run_solid_steps(Solver& solver, StepSchedule& sched, const Recorder& rec, const RunOptions& opt,
                           long progress_every, bool adaptive, OutputFn&& write, const char* label, const char* unit,
                           std::size_t units, const LoopCheckpoints& ck = {})
{
  return run_step_loop(
      sched, rec, opt, progress_every, adaptive, [&](long k, double t, double dt) { solver.advance(k, t, dt); },
      write, progress_line(label, unit, sched, rec, units), [&] { return solver.current_stable_dt(); }, ck);
}

/// Smallest principal stretch of F, sqrt of the smallest eigenvalue of C = F^T F (time.adaptive).
template <class Mat>
double smallest_stretch(const Mat& F)
{
  const Mat C = F.transpose() * F;
  return std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Mat>(C, Eigen::EigenvaluesOnly).eigenvalues()(0)));
}

/// The summary.json fields every solver writes about its loop (docs/outputs.md).
inline void add_loop_fields(nlohmann::json& j, const LoopResult& r, double wall_s, double setup_s)
{
  j["status"] = r.status;
  if (!r.message.empty()) j["error"] = r.message;
  j["wall_s"] = wall_s;
  j["setup_s"] = setup_s;
  j["step_s"] = r.step_s;
  j["step_cpu_s"] = r.step_cpu_s;
  j["output_s"] = r.output_s;
  j["threads"] = omp_get_max_threads();
  j["dt_s"] = r.dt_first;
  j["dt_min_s"] = r.dt_min;
}

}  // namespace sphfem
