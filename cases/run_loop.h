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

/// What a checkpoint stores of the step-size controller (issue 15 item 4): the plan of the current
/// output interval and its step. The stable step itself is a function of the solver's state (which
/// the solver's checkpoint restores), so nothing else carries over from one step to the next.
struct StepControllerState {
  double dt = 0.0;
  double plan_start = 0.0;
  long plan_steps = 0;
  long plan_done = 0;
};

/// Steps of a run and the step controller's state. Outputs land exactly on the interval ends
/// t_out = i * output.interval (and on time.end): within an interval the step is the stable step
/// shortened so that a whole number of steps reaches t_out,
///   dt = remaining / ceil(remaining / dt_stable) <= dt_stable (1e-3 relative slack, kPlanSlack),
/// a plan (start time, step, count) kept while the stable step still needs the same number of
/// steps to t_out and re-made from the current time when it does not, so the steps stay smooth
/// and a constant stable step gives the fixed schedule t = t_start + j dt bit for bit. Leap-frog in
/// kick-drift-kick form (Eq. 12) takes a variable dt step by step. Fixed-step runs (the fluid,
/// time.step) are the variable run with a constant stable step: per_output and n_steps exact.
/// The state is plain data so that a restart can store and restore it (issue 15, branch robust).
struct StepSchedule {
  double dt = 0.0;          ///< the current (last planned) step
  double interval = 0.0;    ///< output.interval [s]
  double end_time = 0.0;    ///< time.end [s]
  long per_output = 1;      ///< steps per output interval at the initial stable step
  long n_steps = 0;         ///< steps to the end at the current dt (exact for a constant stable step)
  long max_steps = -1;      ///< stop after this many steps (-1: none)
  double fixed_step = 0.0;  ///< the stable step given to make(): the step of a fixed schedule
  /// The energy blow-up check (kEnergyBlowUp). Off for manufactured runs (scene.manufactured):
  /// the source does work on the body, so E(t) - E(0) is not an error there (the NaN and
  /// det F checks of the solvers' steps stay).
  bool energy_check = true;
  // Controller state inside the current interval (the plan).
  double plan_start = 0.0;  ///< time the plan started from
  long plan_steps = 0;      ///< steps the plan takes from plan_start to the interval end
  long plan_done = 0;       ///< steps of the plan taken

  /// Relative excess of the planned step over the current stable step that keeps the plan.
  static constexpr double kPlanSlack = 1e-3;

  static StepSchedule make(double dt_stable, double output_interval, double end_time, long max_steps)
  {
    StepSchedule s;
    s.interval = output_interval;
    s.end_time = end_time;
    s.max_steps = max_steps;
    s.fixed_step = dt_stable;
    s.per_output = std::max(1L, static_cast<long>(std::ceil(output_interval / dt_stable - 1e-9)));
    s.dt = output_interval / static_cast<double>(s.per_output);
    s.estimate_steps(0.0, 0);
    return s;
  }
  /// Steps to the end at the current dt after `done` steps at time t (progress lines).
  void estimate_steps(double t, long done)
  {
    n_steps = done + static_cast<long>(std::ceil((end_time - t) / dt - 1e-9));
    if (max_steps >= 0) n_steps = std::min(n_steps, max_steps);
  }
  /// Steps needed from t to t_out at the stable step dt_stable.
  static long steps_to(double remaining, double dt_stable)
  {
    return std::max(1L, static_cast<long>(std::ceil(remaining / dt_stable - 1e-9)));
  }
  /// Starts the interval [t0, t_out] (t0 = the previous interval end); `nominal` its length.
  void begin_interval(double t0, double nominal, double dt_stable)
  {
    plan_start = t0;
    plan_steps = steps_to(nominal, dt_stable);
    plan_done = 0;
    dt = nominal / static_cast<double>(plan_steps);
  }
  /// The end time of the next step from t towards t_out at the stable step dt_stable; sets dt.
  /// The last step of an interval ends on t_out exactly.
  double next(double t, double t_out, double dt_stable)
  {
    // Keep the plan while its step is within kPlanSlack of the stable step and the stable step does
    // not allow fewer steps to t_out; otherwise re-plan. The slack (0.1 %, far inside the solvers'
    // safety factors) stops a stable step hovering at interval / n from splitting the last step of
    // an interval in two (a cylinder at 0.16 m did: 2.5e-3 s steps with a 1.25e-3 s pair).
    const long left = steps_to(t_out - t, dt_stable);
    if (dt > dt_stable * (1.0 + kPlanSlack) || left < plan_steps - plan_done) {  // re-plan from now
      plan_start = t;
      plan_steps = left;
      plan_done = 0;
      dt = (t_out - t) / static_cast<double>(left);
    }
    return planned(t_out);
  }
  StepControllerState controller() const { return {dt, plan_start, plan_steps, plan_done}; }
  /// Continues a checkpointed run (this schedule made from the same case; max_steps may differ).
  void restore(const StepControllerState& c)
  {
    dt = c.dt;
    plan_start = c.plan_start;
    plan_steps = c.plan_steps;
    plan_done = c.plan_done;
  }
  /// The next step of the current plan (a fixed step: no re-planning).
  double planned(double t_out)
  {
    ++plan_done;
    return plan_done == plan_steps ? t_out : plan_start + static_cast<double>(plan_done) * dt;
  }
};

/// Where the step loop stands after a step: what a checkpoint stores and a restart resumes from.
struct LoopPosition {
  long k = 0;                 ///< steps done
  long interval = 1;          ///< output interval of the next step (1-based)
  bool inside = false;        ///< that interval is begun (its plan is in the controller state)
  double time = 0.0;          ///< time reached [s]
  double dt_first = 0.0, dt_min = 0.0, dt_max = 0.0;  ///< LoopResult's, continued by the restart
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
  double dt_max = 0.0;      ///< largest step taken [s]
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
/// interval and at the last step (last_frame: the run ends here); `progress(k, t, result)` prints a
/// line every `progress_every` steps unless quiet; `stable_dt()` is the solver's stable step of its
/// current state, asked before every step when `variable` (the solid solvers: docs/method.md, "Time
/// step"); otherwise the step given to StepSchedule::make is kept (a fixed step: the fluid). The
/// recorder supplies energy_error(), last_total_energy() and initial_energy(). An instability ends
/// the loop with status "unstable": the outputs recorded so far stay. A signal flagged in
/// opt.interrupt ends it after the current step with status "interrupted" (checkpoint, then a last
/// output). `ck` writes checkpoints and resumes from one (LoopCheckpoints).
template <class Recorder, class StepFn, class OutputFn, class ProgressFn, class StableDtFn>
LoopResult run_step_loop(StepSchedule& sched, const Recorder& rec, const RunOptions& opt, long progress_every,
                         bool variable, StepFn&& step, OutputFn&& output, ProgressFn&& progress,
                         StableDtFn&& stable_dt, const LoopCheckpoints& ck = {})
{
  using clock = std::chrono::steady_clock;
  LoopResult r;
  long k = 0, interval0 = 1;
  double t = 0.0;
  bool resume_inside = false;
  if (ck.resume) {
    const LoopPosition& p = *ck.resume;
    k = r.steps_done = p.k;
    interval0 = p.interval;
    resume_inside = p.inside;
    t = r.time = p.time;
    r.dt_first = p.dt_first;
    r.dt_min = p.dt_min;
    r.dt_max = p.dt_max;
  }
  const auto cut_by_max_steps = [&] { return sched.max_steps >= 0 && k >= sched.max_steps; };
  const auto done = [&] { return cut_by_max_steps() || !(t < sched.end_time); };
  const auto checkpoint_index = [&](double time) {
    return ck.interval > 0.0 ? static_cast<long>(std::floor(time / ck.interval + 1e-9)) : 0L;
  };
  long last_checkpoint = checkpoint_index(t);
  const auto timed_output = [&](long k_out, double t_out, bool last_frame) {
    const auto t1 = clock::now();
    if constexpr (std::is_invocable_v<OutputFn, long, double, bool>)
      output(k_out, t_out, last_frame);
    else
      output(k_out, t_out);
    r.output_s += std::chrono::duration<double>(clock::now() - t1).count();
    if (sched.energy_check && rec.energy_error() > kEnergyBlowUp)
      throw InstabilityError(fmt::format("unstable at step {} (t = {:.6e} s): total energy {:.6e} J departs "
                                         "from the initial {:.6e} J by {:.0f} % of its scale (bound {:.0f} %)",
                                         k_out, t_out, rec.last_total_energy(), rec.initial_energy(),
                                         100 * rec.energy_error(), 100 * kEnergyBlowUp));
  };
  try {
    for (long interval = interval0; !done(); ++interval) {
      // Interval ends land exactly on interval * output.interval, and the last on time.end (an end
      // within 1e-9 intervals of a multiple, 80 * 1e-6 against 80e-6, is that multiple).
      const double t_nominal = static_cast<double>(interval) * sched.interval;
      const bool last_interval = t_nominal > sched.end_time - 1e-9 * sched.interval;
      const double t_out = last_interval ? sched.end_time : t_nominal;
      // A restart inside an interval continues its restored plan (the uninterrupted run did not
      // begin the interval again there).
      if (!(resume_inside && interval == interval0)) {
        const double nominal = last_interval && t_nominal != sched.end_time ? t_out - t : sched.interval;
        sched.begin_interval(t, nominal, variable ? stable_dt() : sched.fixed_step);
      }
      while (t < t_out && !cut_by_max_steps()) {
        const double t_new = variable ? sched.next(t, t_out, stable_dt()) : sched.planned(t_out);
        const double dt = sched.dt;
        ++k;
        const auto t0 = clock::now();
        const double c0 = process_cpu_seconds();
        step(k, t_new, dt);
        r.step_s += std::chrono::duration<double>(clock::now() - t0).count();
        r.step_cpu_s += process_cpu_seconds() - c0;
        if (k == 1) r.dt_first = r.dt_min = r.dt_max = dt;
        r.dt_min = std::min(r.dt_min, dt);
        r.dt_max = std::max(r.dt_max, dt);
        r.steps_done = k;
        r.time = t = t_new;
        if (variable) sched.estimate_steps(t, k);
        const bool interval_end = t == t_out, last = done();
        const bool cut = last && t < sched.end_time;  // --max-steps
        const int sig = opt.interrupt ? static_cast<int>(*opt.interrupt) : 0;
        const bool stop = sig != 0 && !last;
        const long index = checkpoint_index(t);
        const bool save = ck.save && (stop || (cut && ck.interval > 0.0) || index > last_checkpoint);
        // The regular output; at a cut or stop with a checkpoint it must be what the uninterrupted
        // run writes (the checkpoint holds it), so the frame a last step forces is left out there.
        if (interval_end || (last && !cut)) timed_output(k, t, last && !(save && (cut || stop)));
        if (save) {
          const LoopPosition p{k, interval_end ? interval + 1 : interval, !interval_end, t, r.dt_first, r.dt_min,
                               r.dt_max};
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
/// `solver.current_stable_dt()` before every step (the stable step of the state its last stress
/// pass saw: docs/method.md, "Time step"), the scene's progress cadence.
template <class Solver, class Recorder, class OutputFn>
LoopResult run_solid_steps(Solver& solver, StepSchedule& sched, const Recorder& rec, const RunOptions& opt,
                           long progress_every, OutputFn&& write, const char* label, const char* unit,
                           std::size_t units, const LoopCheckpoints& ck = {})
{
  return run_step_loop(
      sched, rec, opt, progress_every, true, [&](long k, double t, double dt) { solver.advance(k, t, dt); },
      write, progress_line(label, unit, sched, rec, units), [&] { return solver.current_stable_dt(); }, ck);
}

/// Smallest principal stretch of F, sqrt of the smallest eigenvalue of C = F^T F (diagnostics and tests
/// of the stable-step bounds, materials/wave_speed.h).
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
  j["dt_max_s"] = r.dt_max;
}

}  // namespace sphfem
