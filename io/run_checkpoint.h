// Checkpoints of a solver run (issue 15 item 4): the sections every solver's checkpoint shares
// (meta, loop position, step controller) around the solver's and its recorder's own state, and the
// checks `sphfem run --restart` makes before it continues (build, case, solver). Format in
// io/checkpoint.h and docs/outputs.md. Also the other pieces the three solvers' run() (SPH solid,
// FE, fluid) share around their loop: the state they save, and the end of the run (finish_run).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cases/run_loop.h"
#include "cases/scene.h"
#include "io/checkpoint.h"

namespace sphfem::io {

/// The "meta" section: format name, build id (io/build_info.h), solver, dimension, case file,
/// its text and overrides, the resolved case, step, time and the MPI rank count that wrote it.
nlohmann::json checkpoint_meta(const RunOptions& opt, const Scene& scene, const std::string& solver, long step,
                               double time, int ranks = 1);
/// Reads the meta section of a validated checkpoint.
nlohmann::json read_checkpoint_meta(const CheckpointReader& ck);
/// Refuses (CaseError, exit 2) a checkpoint written by another build or for another solver.
void check_checkpoint_origin(const CheckpointReader& ck, const nlohmann::json& meta, const std::string& solver);
/// Refuses a checkpoint of another case: `scene` (the case given with --restart) must resolve to
/// the case text the checkpoint ran; the message names the first differing line.
void check_checkpoint_case(const CheckpointReader& ck, const nlohmann::json& meta, const Scene& scene);
/// The resolved case as written to case.resolved.toml.
std::string resolved_text(const Scene& scene);
/// Loop position and step controller (both directions).
void archive_loop(StateArchive& ar, LoopPosition& p, StepControllerState& c);

/// The state of a run: the solver's, then its recorder's checkpoint() (the `state` of RunCheckpoints
/// in every solver).
template <class Solver, class Recorder>
auto solver_and_recorder(Solver& solver, Recorder& recorder)
{
  return [&solver, &recorder](StateArchive& ar) {
    solver.checkpoint(ar);
    recorder.checkpoint(ar);
  };
}

/// What both explicit solid solvers (sph/total_lagrangian_checkpoint.cpp,
/// fem_reference/explicit_solid_checkpoint.h) carry from step to step in the same form, as sections
/// "<prefix>.x", ".v", ".acc" (the first half kick uses the previous step's acceleration) and, for a
/// law with history, ".history" and ".history_new" (a pass writes the updated buffer from the
/// committed one, and both are restored).
template <bool has_history, class Points, class History>
void archive_solid_motion(StateArchive& ar, const std::string& prefix, Points& x, Points& v, Points& acc,
                          History& history, History& history_new)
{
  ar.sized_field(prefix + ".x", x);
  ar.sized_field(prefix + ".v", v);
  ar.sized_field(prefix + ".acc", acc);
  if constexpr (has_history) {
    ar.sized_field(prefix + ".history", history);
    ar.sized_field(prefix + ".history_new", history_new);
  }
}

/// A sum each MPI rank accumulates over its own rows (plastic dissipation, wall projections, ...):
/// section `name` holds the total (what a one-rank checkpoint holds), `name.ranks` the shares in
/// rank order. Saving (rank 0): `shares` holds every rank's share (parallel::gather_shares; {mine}
/// on one rank). Loading on `ranks` ranks as `rank`: on the rank count that wrote the checkpoint
/// every rank continues its own share, so the rank-summed figures continue bitwise; on another
/// count (positions, velocities and histories are global, so a restart may change it) rank 0 takes
/// the total and the other ranks 0: the later sums differ from the uninterrupted run's by rounding.
template <class T>
void archive_rank_shares(StateArchive& ar, const std::string& name, const std::vector<T>& shares, T& mine, int rank,
                         int ranks)
{
  T total{};
  std::vector<T> all = shares;
  if (ar.saving())
    for (const T& s : shares) total += s;
  ar.field(name, total);
  ar.field(name + ".ranks", all);
  if (ar.saving()) return;
  if (static_cast<int>(all.size()) == ranks)
    mine = all[static_cast<std::size_t>(rank)];
  else
    mine = rank == 0 ? total : T{};
}

/// Where this process stands in an MPI run, for the checkpoint hooks: under MPI (size > 1) every
/// rank calls the save hook at the same step (the loop's decisions are agreed), `gather` (a
/// collective: the other ranks' rows and shares onto rank 0, parallel/state_gather.h) runs on
/// every rank, and rank 0 alone writes; a restart reads the checkpoint on every rank.
struct CheckpointRanks {
  int rank = 0, size = 1;
  std::function<void()> gather;  ///< null on one rank
};

/// The end of every solver's run(): adds peak_rss_bytes and machine to the solver's summary entry
/// `j`, merges it under `solver` into out_dir/summary.json, prints "<solver>: <status> in W s (set-up S
/// s, steps T s, output O s), <details>" unless --quiet, then throws InstabilityError (exit 3) when the
/// loop stopped unstable: the summary of an unstable run is written first.
void finish_run(const RunOptions& opt, const std::string& solver, nlohmann::json& j, const LoopResult& loop,
                double wall_s, const std::string& details);

/// Writes out_dir/<solver>/checkpoint/state.bin: meta, loop, then `state(ar)` (solver, recorder).
template <class StateFn>
void save_run_checkpoint(const RunOptions& opt, const Scene& scene, const std::string& solver, const LoopPosition& p,
                         const StepSchedule& sched, StateFn&& state, int ranks = 1)
{
  CheckpointWriter w;
  StateArchive ar(w);
  std::string meta = checkpoint_meta(opt, scene, solver, p.k, p.time, ranks).dump(1);
  ar.field("meta", meta);
  LoopPosition pos = p;
  StepControllerState c = sched.controller();
  archive_loop(ar, pos, c);
  state(ar);
  w.write(checkpoint_path(opt.out_dir, solver));
}

/// Reads the checkpoint back (already checked by the CLI): restores the schedule and the state
/// through `state(ar)`, returns where the loop resumes.
template <class StateFn>
LoopPosition load_run_checkpoint(const RunOptions& opt, const std::string& solver, StepSchedule& sched,
                                 StateFn&& state)
{
  const CheckpointReader ck(checkpoint_path(opt.out_dir, solver));
  check_checkpoint_origin(ck, read_checkpoint_meta(ck), solver);
  StateArchive ar(ck);
  LoopPosition pos;
  StepControllerState c;
  archive_loop(ar, pos, c);
  sched.restore(c);
  state(ar);
  return pos;
}

/// The checkpoint hooks of a solver's run() for run_step_loop. `state(ar)` saves or restores the
/// solver and its recorder (their checkpoint() members); on a restart the constructor restores the
/// schedule and the state and hooks() resumes the loop there, else `start()` sets up the initial
/// state. Holds the resume position the hooks point to: keep it alive over the loop. Under MPI
/// (`ranks`, CheckpointRanks) the save hook gathers on every rank and writes on rank 0.
class RunCheckpoints {
 public:
  template <class StateFn, class StartFn>
  RunCheckpoints(const RunOptions& opt, const Scene& scene, const std::string& solver, StepSchedule& sched,
                 StateFn state, StartFn&& start, CheckpointRanks ranks = {})
  {
    hooks_.interval = opt.checkpoint_interval;
    hooks_.save = [&opt, &scene, solver, &sched, state, ranks](const LoopPosition& p) {
      if (ranks.gather) ranks.gather();
      if (ranks.rank == 0) save_run_checkpoint(opt, scene, solver, p, sched, state, ranks.size);
    };
    if (opt.restart) {
      resume_ = load_run_checkpoint(opt, solver, sched, state);
      hooks_.resume = &resume_;
    } else {
      start();
    }
  }
  RunCheckpoints(const RunCheckpoints&) = delete;
  RunCheckpoints& operator=(const RunCheckpoints&) = delete;
  const LoopCheckpoints& hooks() const { return hooks_; }

 private:
  LoopCheckpoints hooks_;
  LoopPosition resume_;
};

}  // namespace sphfem::io
