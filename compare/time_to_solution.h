// `sphfem bench --time-to-solution` (issue 13 item 4): what a converged answer costs on each solver.
// For each study (a case, its coarsest spacing, a number of levels halving it: by default the
// convergence studies of scripts/validate.sh, Taylor bar R/2.5 and R/5, oscillating cylinder 0.16,
// 0.08 and 0.04 m) it runs -- or reuses -- the levels through run_convergence (compare/convergence.h:
// the same child runs, the same reuse rule: case text, spacing and build must match), and reports
// per run the wall time to time.end, the steps, the step range, and the error of each headline
// metric against the study's reference: the finest FE run when FE is in the study (both solvers
// then measured against the same run), else the finest run of the same solver. Headline metrics:
// Taylor bar (a wall case) final length, impact radius, max plastic strain (relative differences);
// other solid cases the tip-displacement history, the centreline distance and the displacement
// field (relative, compare_runs' definitions). Written as DIR/time_to_solution.json
// (docs/outputs.md); reports/performance.py draws the fronts from it.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sphfem::compare {

struct TimeToSolutionStudy {
  std::string case_file;
  double coarsest_spacing = 0.0;  ///< [m] level 0; level k has coarsest_spacing / 2^k
  int levels = 2;
};

/// The studies of scripts/validate.sh's convergence section (so that `make validate` reuses them).
std::vector<TimeToSolutionStudy> default_time_to_solution_studies();

/// Parses "CASE.toml:SPACING:LEVELS" (throws CompareError naming the form).
TimeToSolutionStudy parse_time_to_solution_study(const std::string& text);

struct TimeToSolutionOptions {
  std::vector<TimeToSolutionStudy> studies;
  std::vector<std::string> solvers{"sph", "fem"};
  std::string studies_dir;          ///< each study in studies_dir/<case name>
  std::string out_dir;              ///< time_to_solution.json goes here
  std::vector<std::string> sets;    ///< --set overrides for every run
  int threads = 0;                  ///< per run (0: OpenMP default)
  bool force = false;
  bool quiet = false;
  std::string binary;               ///< the sphfem executable to spawn
};

/// The headline error metrics of a study's runs: the Taylor-bar ones when the study has them,
/// else the centreline / tip-history / field ones. Pairs of (key, label).
std::vector<std::pair<std::string, std::string>> headline_metrics(const nlohmann::json& convergence);

/// The time-to-solution entry of one finished study (convergence.json of run_convergence); reads
/// each run's summary.json for its steps and step range.
nlohmann::json time_to_solution_entry(const nlohmann::json& convergence, const std::string& study_dir);

/// Runs (or reuses) every study, writes out_dir/time_to_solution.json and returns it.
nlohmann::json run_time_to_solution(const TimeToSolutionOptions& options);

}  // namespace sphfem::compare
