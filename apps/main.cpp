// sphfem: corrected SPH (Bonet et al. 2004) and deal.II finite-element references on one node set.
#include <iostream>

#include <fmt/format.h>

#include "apps/commands.h"
#include "apps/fem_plugin.h"
#include "apps/install_paths.h"
#include "compare/compare_runs.h"
#include "cases/case_reader.h"
#include "cases/run_control.h"
#include "parallel/mpi_env.h"

int main(int argc, char** argv)
{
  using namespace sphfem;
  // MPI only when launched by mpirun (parallel/mpi_env.h); finalised when main returns.
  parallel::Session mpi_session(argc, argv);
  CLI::App app{"sphfem: corrected-SPH solids and fluids with deal.II finite-element references"};
  app.require_subcommand(1);
  app::add_run_command(app);
  app::add_describe_command(app);
  app::add_bench_command(app);
  app::add_compare_command(app);
  app::add_converge_command(app);
  app::add_diff_command(app);
  bool debug_mapped = false;  // hidden diagnostic (apps/fem_plugin.h)
  app.add_flag("--debug-mapped-libraries", debug_mapped, "list the shared objects mapped at the end")->group("");
  app::add_validate_command(app);
  app::add_report_command(app);
  app::add_score_command(app);
  try {  // find_tolerances' fallback: this executable's shipped cases, never a source tree it was built from
    compare::set_shipped_cases_dir((app::data_dir() / "cases").string());
  } catch (const std::exception&) {
    compare::set_shipped_cases_dir("");
  }
  // Under MPI (issue 14) bad input and an unstable run are decisions every rank takes alike (the
  // same case, the same agreed step loop): rank 0 alone prints them, instead of once per rank. An
  // internal error may be one rank's own: every rank prints it, naming itself.
  const bool root = parallel::rank() == 0;
  const std::string who = parallel::size() > 1 ? fmt::format(" (rank {} of {})", parallel::rank(), parallel::size()) : "";
  try {
    app.parse(argc, argv);
    if (debug_mapped) app::print_mapped_libraries();
  } catch (const CLI::ParseError& e) {
    const int rc = root ? app.exit(e) : e.get_exit_code();
    return rc == 0 ? 0 : app::bad_input;
  } catch (const app::ExitWith& e) {
    return e.code;
  } catch (const CaseError& e) {
    if (root) fmt::print(stderr, "error: {}\n", e.what());
    return app::bad_input;
  } catch (const InstabilityError& e) {
    if (root) fmt::print(stderr, "error: {}\nThe last good output is kept.\n", e.what());
    return app::unstable;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error{}: {}\n", who, e.what());
    return app::internal_error;
  }
  return app::ok;
}
