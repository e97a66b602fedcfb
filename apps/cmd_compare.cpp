// sphfem compare DIR [--solver sph] [--reference fem] [--reference-dir DIR2] [--times t,...]
//                    [--fields a,...] [--tolerances FILE] [--interpolate] [--require-reference]
// Writes DIR/metrics.json and DIR/compare/*.csv (docs/outputs.md).
#include <memory>

#include <fmt/format.h>

#include "apps/commands.h"
#include "apps/option_checks.h"
#include "cases/case_reader.h"
#include "compare/compare_runs.h"
#include "compare/series.h"
#include "compare/tolerances.h"

namespace sphfem::app {

void add_compare_command(CLI::App& app)
{
  auto o = std::make_shared<compare::CompareOptions>();
  CLI::App* cmd = app.add_subcommand("compare", "Compare two solvers' outputs of one case (SPH against FE by default)");
  cmd->add_option("dir", o->run_dir, "run directory holding sph/ and fem/ (as written by sphfem run --out DIR)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--solver", o->solver, "the solver compared")->capture_default_str();
  cmd->add_option("--reference", o->reference, "the reference solver")->capture_default_str();
  cmd->add_option("--reference-dir", o->reference_dir, "run directory of the reference (default: DIR)");
  cmd->add_option("--times", o->times, "centreline / field times [s] (default: [compare] times of the case's "
                                       "tolerances.toml, else T/3, 2T/3, T)")
      ->delimiter(',')
      ->check(non_negative_time);
  cmd->add_option("--fields", o->fields, "point arrays to compare (default: all common)")->delimiter(',');
  cmd->add_option("--tolerances", o->tolerances, "tolerances file (default: the case's tolerances.toml)");
  cmd->add_flag("--interpolate", o->interpolate,
                "the outputs have different node sets: interpolate the reference (default: refuse)");
  cmd->add_flag("--require-reference", o->require_reference, "fail when the reference output is missing");
  cmd->callback([o] {
    nlohmann::json m;
    try {
      m = compare::compare_runs(*o);
    } catch (const compare::CompareError& e) {
      throw CaseError(e.what());
    }
    fmt::print("compare: {} against {} ({}), {} nodes\n", o->solver, m["reference"].is_null() ? "nothing" : o->reference,
               m["comparison"].get<std::string>(), m["nodes"].get<long>());
    if (m.contains("centreline"))
      for (const auto& t : m["centreline"]["times"])
        if (t.contains("max_rel_length"))
          fmt::print("compare: centreline at t = {:.4g} s: max {:.4e} m ({:.3f} % of L), RMS {:.4e} m ({:.3f} % of L)\n",
                     t["time_s"].get<double>(), t["max_distance_m"].get<double>(),
                     100 * t["max_rel_length"].get<double>(), t["rms_distance_m"].get<double>(),
                     100 * t["rms_rel_length"].get<double>());
    if (m.contains("tip_history"))
      fmt::print("compare: tip history: max {:.4e} m ({:.3f} % of max |u_ref|)\n",
                 m["tip_history"]["max_distance_m"].get<double>(), 100 * m["tip_history"]["max_rel"].get<double>());
    for (const auto& c : m["checks"]) {
      const std::string st = c["status"];
      fmt::print("compare: check {:<40} {:>12} {} {}\n", c["metric"].get<std::string>(),
                 c["value"].is_null() ? std::string("-") : fmt::format("{:.4e}", c["value"].get<double>()),
                 c["max"].is_null() ? fmt::format(">= {:.4e}", c["min"].get<double>())
                                    : fmt::format("<= {:.4e}", c["max"].get<double>()),
                 st);
    }
    fmt::print("compare: wrote {}/metrics.json and {}/compare/\n", o->run_dir, o->run_dir);
  });
}

}  // namespace sphfem::app
