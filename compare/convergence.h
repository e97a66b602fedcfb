// `sphfem converge CASE --levels N`: the case at N resolutions, spacing h_k = h_0 / 2^k
// (h_0 = discretisation.spacing of the case, after --set), run through `sphfem run` itself (a
// child process per run, so each level's wall time and memory are its own). A finished level is
// reused (unless --force) only when its case text (case.resolved.toml: every key the run read),
// its spacing and the build that made it (summary.json `build`: commit, compiler, build type and
// flags, io/build_info.h) all match this study and this executable; otherwise it is rerun and the
// reason printed (reuse_decision). Each level's commit is in convergence.json. Errors of each level
// against the reference (the finest FE run when FE is in the study, else the finest run of the
// same solver: self-convergence), observed orders by least squares over the finest three levels
// with a non-zero error, Richardson extrapolation of scalar metrics over the finest three
// levels, and wall time per level (docs/outputs.md):
//   DIR/level_k/                 the run directories (sph/, fem/, summary.json, metrics.json)
//   DIR/convergence.json         everything below, plus provenance and checks
//   DIR/convergence_errors.csv   solver, level, spacing_m, n_nodes, wall_s, metric, error
//   DIR/convergence_orders.csv   solver, metric, order, levels_used
//   DIR/convergence_scalars.csv  solver, level, spacing_m, metric, value (level "richardson": extrapolated)
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/build_info.h"

namespace sphfem::compare {

/// Slope of log(error) against log(h), least squares over the (up to) `finest` smallest h with a
/// positive finite error. `valid` is false with fewer than two such levels.
struct OrderFit {
  double order = 0.0;
  int levels_used = 0;
  bool valid = false;
};
OrderFit fit_order(const std::vector<double>& h, const std::vector<double>& error, int finest = 3);

/// Richardson extrapolation from the finest three values f1, f2, f3 at h1 > h2 > h3 with a
/// constant ratio r = h1/h2 = h2/h3: p = ln((f1-f2)/(f2-f3)) / ln r, f* = f3 + (f3-f2)/(r^p - 1).
/// `valid` is false (with a note) for fewer than three levels, a non-constant ratio, or
/// oscillatory / stalled convergence.
struct Richardson {
  double order = 0.0;
  double extrapolated = 0.0;
  double finest = 0.0;
  bool valid = false;
  std::string note;
};
Richardson richardson(const std::vector<double>& h, const std::vector<double>& f);

struct ConvergeOptions {
  std::string case_file;
  int levels = 3;
  std::vector<std::string> solvers{"sph"};  ///< "sph", "fem"
  std::string out_dir;                      ///< default: convergence/<case name>
  std::vector<std::string> sets;            ///< --set overrides passed to every run
  std::vector<double> times;                ///< centreline / field times (default: as compare)
  std::string tolerances;                   ///< default: the case's tolerances.toml
  bool force = false;                       ///< rerun levels already done
  int threads = 0;
  std::string binary;                       ///< the sphfem executable to spawn
  int jobs = 1;                             ///< runs at once (--jobs; two solvers of a level never together)
  int ranks = 0;                            ///< > 0: each run under `<mpiexec> -np ranks` (--ranks)
  std::string mpiexec = "mpirun";           ///< the MPI launcher and its options (--mpiexec, split on spaces)
  bool quiet = false;
};

/// Whether the run of `solver` in level directory `dir` can stand for a level at spacing `spacing`
/// of a study whose resolved case text is `case_text` (case.resolved.toml after its comment
/// line), made by `build`: it must have finished (status "completed", frames written), at the same
/// spacing (relative 1e-9), from the same case text and by the same build (BuildInfo::id). When
/// not, `reason` says which differs first (e.g. "built by abc123 ..., this build is def456 ...").
struct ReuseDecision {
  bool reuse = false;
  std::string reason;
};
ReuseDecision reuse_decision(const std::string& dir, const std::string& solver, double spacing,
                             const std::string& case_text, const io::BuildInfo& build);

/// Runs the study and returns convergence.json (also written). Throws CompareError for bad input
/// and std::runtime_error naming the level and its log when a run fails.
nlohmann::json run_convergence(const ConvergeOptions& options);

}  // namespace sphfem::compare
