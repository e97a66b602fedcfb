// Sub-commands of the sphfem command line; each file adds one to the CLI11 app.
#pragma once

#include <CLI/CLI.hpp>

namespace sphfem::app {

/// Exit codes: 0 success, 1 internal error, 2 bad input (case file / arguments), 3 unstable run,
/// 4 outputs differ from the gold (sphfem diff).
enum ExitCode : int { ok = 0, internal_error = 1, bad_input = 2, unstable = 3, differs = 4 };

/// Thrown by a sub-command whose outcome is an exit code other than 0 without an error message.
struct ExitWith {
  int code;
};

void add_run_command(CLI::App& app);
void add_describe_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_converge_command(CLI::App& app);
void add_diff_command(CLI::App& app);
void add_validate_command(CLI::App& app);
void add_report_command(CLI::App& app);
void add_score_command(CLI::App& app);

}  // namespace sphfem::app
