// `sphfem compare DIR`: one solver's output against a reference output (by default DIR/sph
// against DIR/fem, the same node set). Writes DIR/metrics.json and the CSV tables of
// DIR/compare/ (docs/outputs.md):
//   centrelines.csv   centreline points of both solvers at the chosen times, and their distance
//   field_errors.csv  L2 / Linf differences of every common point array at those times
//   tip_history.csv   tip displacement of both solvers at every output time, and their distance
//   midplane.csv      reference mid-plane (z = const through the axis) node values at those
//                     times: positions and every scalar point array (Fig. 4 analogue)
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sphfem::compare {

struct CompareOptions {
  std::string run_dir;                ///< DIR holding <solver>/ and (by default) <reference>/
  std::string solver = "sph";
  std::string reference = "fem";
  std::string reference_dir;          ///< where <reference>/ lives (default: run_dir)
  std::vector<double> times;          ///< [s]; default: [compare] times of the tolerances, else T/3, 2T/3, T
  std::vector<std::string> fields;    ///< default: every point array both outputs hold
  std::string tolerances;             ///< default: find_tolerances(run_dir)
  bool interpolate = false;           ///< different node sets: interpolate the reference (convergence studies)
  bool require_reference = false;     ///< missing reference output: error instead of a one-solver report
  bool write = true;                  ///< write metrics.json and the CSV tables
  std::string out_dir;                ///< default: run_dir
  int axis = 1;                       ///< body axis (cylinders: y)
};

/// Runs the comparison and returns metrics.json. Throws CompareError (bad input: missing
/// outputs, node sets that do not match).
nlohmann::json compare_runs(const CompareOptions& options);

/// The case file a run was made from: FILE of the first line "# Resolved from FILE: ..." of
/// DIR/case.resolved.toml (io/solid_recorder.cpp writes it); "" when there is none.
std::string resolved_from(const std::string& run_dir);

/// The case's tolerances.toml: next to the case file named in DIR/case.resolved.toml, else
/// <shipped cases dir>/<case name>/tolerances.toml; "" when there is none.
std::string find_tolerances(const std::string& run_dir);

/// The shipped cases find_tolerances falls back to. The sphfem executable sets its data
/// directory's cases/ (apps/install_paths.h: an install's <prefix>/share/sphfem/cases, so that an
/// install never looks into the source tree it was built from; "" when that cannot be resolved);
/// programs that set nothing (the test executables) use the source tree's cases/.
void set_shipped_cases_dir(const std::string& dir);

/// "0.5" style key suffix for a time [s] in scalar names: "centreline.max_rel@0.5".
std::string time_key(double t);

}  // namespace sphfem::compare
