// The shared run driver (cases/run_loop.h): outputs on whole steps at exact interval ends, the
// variable step of the solid solvers (a stable step asked before every step), the energy blow-up
// stop, and the smallest principal stretch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "cases/run_loop.h"

using namespace sphfem;

namespace {

struct FakeRecorder {
  double error = 0.0;
  double energy_error() const { return error; }
  double last_total_energy() const { return 1.0 + error; }
  double initial_energy() const { return 1.0; }
};

RunOptions quiet()
{
  RunOptions o;
  o.quiet = true;
  return o;
}

}  // namespace

TEST(RunLoop, FixedScheduleOutputsOnWholeStepsAndEndsOnTime)
{
  // dt_stable = 0.3 s, interval 1 s: 4 steps of 0.25 s per interval; end 2.5 s: 10 steps.
  auto sched = StepSchedule::make(0.3, 1.0, 2.5, -1);
  EXPECT_EQ(sched.per_output, 4);
  EXPECT_DOUBLE_EQ(sched.dt, 0.25);
  EXPECT_EQ(sched.n_steps, 10);
  FakeRecorder rec;
  std::vector<double> step_times, output_times;
  double t_prev = 0.0;
  const LoopResult r = run_step_loop(
      sched, rec, quiet(), 1, false,
      [&](long k, double t, double dt) {
        EXPECT_NEAR(t - t_prev, dt, 1e-15) << k;
        t_prev = t;
        step_times.push_back(t);
      },
      [&](long, double t) { output_times.push_back(t); }, [](long, double, const LoopResult&) {},
      [] { return 1.0; });
  EXPECT_EQ(r.status, "completed");
  EXPECT_EQ(r.steps_done, 10);
  ASSERT_EQ(output_times.size(), 3u);  // 1 s, 2 s and the last step at 2.5 s
  EXPECT_EQ(output_times[0], 1.0);     // exactly: interval ends are set, not accumulated
  EXPECT_EQ(output_times[1], 2.0);
  EXPECT_NEAR(output_times[2], 2.5, 1e-15);
}

TEST(RunLoop, VariableStepHitsOutputTimesExactlyAndNeverExceedsTheStableStep)
{
  // The stable step shrinks by 3 % a step from 0.3 s (a compressing impact face), over 3 s with
  // outputs every second: each step is at most the stable step of the state it starts from, the
  // outputs land on 1, 2, 3 s exactly (set, not accumulated), and the steps add up to the end.
  auto sched = StepSchedule::make(0.3, 1.0, 3.0, -1);
  FakeRecorder rec;
  double stable = 0.3, asked = 0.0;
  std::vector<double> dts, outputs;
  double t_prev = 0.0;
  const LoopResult r = run_step_loop(
      sched, rec, quiet(), 1, true,
      [&](long k, double t, double dt) {
        EXPECT_LE(dt, asked * (1.0 + StepSchedule::kPlanSlack)) << k;  // the plan's 0.1 % slack
        EXPECT_NEAR(t - t_prev, dt, 1e-15) << k;
        t_prev = t;
        dts.push_back(dt);
        stable *= 0.97;  // the state after the step
      },
      [&](long, double t) { outputs.push_back(t); }, [](long, double, const LoopResult&) {},
      [&] { return asked = stable; });
  EXPECT_EQ(r.status, "completed");
  ASSERT_EQ(outputs.size(), 3u);
  EXPECT_EQ(outputs[0], 1.0);
  EXPECT_EQ(outputs[1], 2.0);
  EXPECT_EQ(outputs[2], 3.0);
  double t = 0.0;
  for (double dt : dts) t += dt;
  EXPECT_NEAR(t, 3.0, 1e-14);
  EXPECT_EQ(r.steps_done, static_cast<long>(dts.size()));
  EXPECT_DOUBLE_EQ(r.dt_first, dts.front());
  EXPECT_DOUBLE_EQ(r.dt_min, *std::min_element(dts.begin(), dts.end()));
  EXPECT_DOUBLE_EQ(r.dt_max, *std::max_element(dts.begin(), dts.end()));
  // Not much below the stable step either: dt = remaining / ceil(remaining / dt_stable) loses at most
  // one step per interval, so the count is within 3 (intervals) of the integral of 1/dt_stable.
  // dt_stable(k) = 0.3 * 0.97^k: sum until the time reaches 3 s.
  double tt = 0.0, s = 0.3;
  long ideal = 0;
  while (tt < 3.0) tt += s, s *= 0.97, ++ideal;
  EXPECT_LE(r.steps_done, ideal + 3);
  EXPECT_GE(r.steps_done, ideal - 1);  // the plan may exceed the stable step by kPlanSlack
}

TEST(RunLoop, HoveringStableStepDoesNotSplitSteps)
{
  // A stable step alternating 1e-6 relative either side of interval / 4 keeps 4 equal steps per
  // interval (the plan's slack), instead of a half-step pair whenever it falls just below.
  auto sched = StepSchedule::make(0.25, 1.0, 3.0, -1);
  FakeRecorder rec;
  std::vector<double> dts;
  long k = 0;
  run_step_loop(
      sched, rec, quiet(), 1, true, [&](long, double, double dt) { dts.push_back(dt); }, [](long, double) {},
      [](long, double, const LoopResult&) {}, [&] { return 0.25 * (1.0 + ((++k % 2) ? 1e-6 : -1e-6)); });
  ASSERT_EQ(dts.size(), 12u);
  for (double dt : dts) EXPECT_NEAR(dt, 0.25, 1e-15);
}

TEST(RunLoop, ConstantStableStepGivesEqualStepsInsideAnInterval)
{
  // Smooth steps: a constant stable step of 0.3 s gives 4 equal steps of 0.25 s per 1 s interval
  // (the variable loop reproduces the fixed schedule), whatever the rounding of t_out - t.
  auto sched = StepSchedule::make(0.3, 1.0, 5.0, -1);
  FakeRecorder rec;
  std::vector<double> dts;
  run_step_loop(
      sched, rec, quiet(), 1, true, [&](long, double, double dt) { dts.push_back(dt); }, [](long, double) {},
      [](long, double, const LoopResult&) {}, [] { return 0.3; });
  ASSERT_EQ(dts.size(), 20u);
  for (double dt : dts) EXPECT_DOUBLE_EQ(dt, 0.25);
}

TEST(RunLoop, EnergyBlowUpStopsTheRunAtTheOutputStep)
{
  auto sched = StepSchedule::make(0.1, 0.5, 10.0, -1);
  FakeRecorder rec;
  int outputs = 0;
  const LoopResult r = run_step_loop(
      sched, rec, quiet(), 1, false, [](long, double, double) {},
      [&](long, double) {
        if (++outputs == 3) rec.error = 2.0 * kEnergyBlowUp;
      },
      [](long, double, const LoopResult&) {}, [] { return 1.0; });
  EXPECT_EQ(r.status, "unstable");
  EXPECT_EQ(r.steps_done, 15);  // the third output step
  EXPECT_NE(r.message.find("step 15"), std::string::npos) << r.message;
}

TEST(RunLoop, MaxStepsStopsEarlyWithAnOutput)
{
  auto sched = StepSchedule::make(0.1, 1.0, 10.0, 7);
  FakeRecorder rec;
  std::vector<long> out_steps;
  const LoopResult r = run_step_loop(
      sched, rec, quiet(), 1, false, [](long, double, double) {}, [&](long k, double) { out_steps.push_back(k); },
      [](long, double, const LoopResult&) {}, [] { return 1.0; });
  EXPECT_EQ(r.steps_done, 7);
  ASSERT_EQ(out_steps.size(), 1u);
  EXPECT_EQ(out_steps[0], 7);
}

// Checkpoint and restart (issue 15 item 4): a run stopped by a signal after a checkpoint and
// resumed from the saved position and schedule takes exactly the steps (k, dt) and outputs (k, t)
// of the uninterrupted run, stopped inside an interval and on an interval end, with a fixed and
// with a variable schedule (its stable step a function of the state, here of the step count).
namespace {

struct Trace {
  std::vector<std::pair<long, double>> steps, outputs;
  LoopPosition position;
  StepControllerState controller;
};

/// Runs to the end (stop_at = 0), or stops after step stop_at (a signal raised during it). The
/// outputs a stopped run writes after its checkpoint (its last frame) are not in the trace: the
/// checkpoint does not hold them, the resumed run writes what the uninterrupted one does.
Trace run_split(bool adaptive, long stop_at, const Trace* resume = nullptr)
{
  auto sched = StepSchedule::make(0.3, 1.0, 4.5, -1);
  if (resume) sched.restore(resume->controller);
  FakeRecorder rec;
  Trace tr;
  volatile std::sig_atomic_t flag = 0;
  RunOptions opt = quiet();
  opt.interrupt = &flag;
  bool checkpointed = false;
  long state = resume ? resume->position.k : 0;  // the "solver state": steps taken
  LoopCheckpoints ck;
  ck.save = [&](const LoopPosition& p) {
    tr.position = p;
    tr.controller = sched.controller();
    checkpointed = true;
  };
  if (resume) ck.resume = &resume->position;
  const LoopResult r = run_step_loop(
      sched, rec, opt, 1, adaptive,
      [&](long k, double, double dt) {
        tr.steps.push_back({k, dt});
        state = k;
        if (k == stop_at) flag = SIGINT;
      },
      [&](long k, double t) {
        if (!checkpointed) tr.outputs.push_back({k, t});
      },
      [](long, double, const LoopResult&) {}, [&] { return 0.3 / (1.0 + 0.05 * static_cast<double>(state)); }, ck);
  EXPECT_EQ(r.status, stop_at > 0 ? "interrupted" : "completed");
  if (stop_at > 0) {
    EXPECT_EQ(r.steps_done, stop_at);
  }
  return tr;
}

}  // namespace

TEST(RunLoop, RestartFromACheckpointRepeatsTheUninterruptedSteps)
{
  for (bool adaptive : {false, true})
    for (long stop : {3L, 4L, 9L}) {  // inside the first interval (4 steps of 0.25 s), on its end, later
      const Trace whole = run_split(adaptive, 0);
      const Trace first = run_split(adaptive, stop);
      EXPECT_EQ(first.position.k, stop);
      const Trace second = run_split(adaptive, 0, &first);
      auto steps = first.steps, outputs = first.outputs;
      steps.insert(steps.end(), second.steps.begin(), second.steps.end());
      outputs.insert(outputs.end(), second.outputs.begin(), second.outputs.end());
      EXPECT_EQ(steps, whole.steps) << "stop " << stop << " adaptive " << adaptive;  // dt compared exactly
      EXPECT_EQ(outputs, whole.outputs) << "stop " << stop << " adaptive " << adaptive;
    }
}

TEST(RunLoop, MaxStepsWithCheckpointsSavesBeforeTheLastFrame)
{
  // --max-steps 6 with checkpoints on: the checkpoint is taken after step 6 (inside the second
  // interval), before the output that ends the run there.
  auto sched = StepSchedule::make(0.3, 1.0, 4.5, 6);
  FakeRecorder rec;
  std::vector<long> events;  // output k, or -k for the checkpoint
  LoopCheckpoints ck;
  ck.interval = 100.0;  // on, but never crossed
  ck.save = [&](const LoopPosition& p) { events.push_back(-p.k); };
  const LoopResult r = run_step_loop(
      sched, rec, quiet(), 1, false, [](long, double, double) {}, [&](long k, double) { events.push_back(k); },
      [](long, double, const LoopResult&) {}, [] { return 0.3; }, ck);
  EXPECT_EQ(events, (std::vector<long>{4, -6, 6}));
  EXPECT_EQ(r.steps_done, 6);
  EXPECT_DOUBLE_EQ(r.time, 1.5);  // 4 steps of 0.25 s, then 2 of the second interval: a restart continues to 4.5 s
}

TEST(RunLoop, SmallestStretchIsRotationInvariant)
{
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d U = Eigen::Vector3d(2.0, 0.05, 1.3).asDiagonal();
  EXPECT_NEAR(smallest_stretch(Eigen::Matrix3d(R * U)), 0.05, 1e-14);
  // Simple shear gamma: the smallest stretch is sqrt(1 + g^2/4) - g/2.
  Eigen::Matrix2d S;
  S << 1.0, 3.0, 0.0, 1.0;
  EXPECT_NEAR(smallest_stretch(S), std::sqrt(1.0 + 2.25) - 1.5, 1e-14);
}
