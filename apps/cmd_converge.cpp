// sphfem converge CASE.toml --levels N [--solver sph|fem|both] [--out DIR] [--set key=value]...
//                 [--times t,...] [--force] [--threads N] [--jobs N] [--ranks R [--mpiexec CMD]]
// Runs the case at N resolutions (spacing halved each level) through `sphfem run`, then writes
// the error table, observed orders, Richardson values and run times (docs/outputs.md).
// --jobs N runs up to N levels / solvers at once (a level's two solvers one after the other: they
// share its directory); --ranks R runs each under `mpirun -np R` (issue 14 item 6), so a study
// fills a workstation or a cluster node: e.g. --jobs 2 --ranks 4 --threads 2 on 16 cores.
#include <memory>

#include <fmt/format.h>
#include <unistd.h>

#include "apps/commands.h"
#include "apps/fem_plugin.h"
#include "apps/option_checks.h"
#include "cases/case_reader.h"
#include "compare/convergence.h"
#include "compare/series.h"

namespace sphfem::app {

namespace {
std::string self_executable()
{
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) throw std::runtime_error("converge: cannot find the sphfem executable (/proc/self/exe)");
  buf[n] = '\0';
  return buf;
}
}  // namespace

void add_converge_command(CLI::App& app)
{
  auto o = std::make_shared<compare::ConvergeOptions>();
  auto solver = std::make_shared<std::string>("sph");
  CLI::App* cmd = app.add_subcommand("converge", "Run a case at several resolutions and fit convergence orders");
  cmd->add_option("case", o->case_file, "case file (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--levels", o->levels, "number of resolutions (spacing halved each level)")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  cmd->add_option("--solver", *solver, "solver(s)")->check(CLI::IsMember({"sph", "fem", "both"}))->capture_default_str();
  cmd->add_option("--out", o->out_dir, "study directory (default convergence/<case.name>)");
  cmd->add_option("--set", o->sets, "override a case key for every run: section.key=value (repeatable)");
  cmd->add_option("--times", o->times, "centreline / field times [s]")->delimiter(',')->check(non_negative_time);
  cmd->add_option("--tolerances", o->tolerances, "tolerances file (default: next to the case file)");
  cmd->add_option("--threads", o->threads, "OpenMP threads per run")->check(positive_integer);
  cmd->add_flag("--force", o->force, "rerun levels already done");
  cmd->add_option("--jobs", o->jobs, "runs at once (levels and solvers; default 1)")->check(positive_integer);
  cmd->add_option("--ranks", o->ranks, "run each level under `<mpiexec> -np R` (a build with MPI)")
      ->check(positive_integer);
  cmd->add_option("--mpiexec", o->mpiexec, "MPI launcher and its options for --ranks, split on spaces")
      ->capture_default_str();
  cmd->add_flag("--quiet", o->quiet, "no progress lines");
  cmd->callback([o, solver] {
    o->solvers = *solver == "both" ? std::vector<std::string>{"sph", "fem"} : std::vector<std::string>{*solver};
    o->binary = self_executable();
#ifndef SPHFEM_HAVE_MPI
    if (o->ranks > 0) throw CaseError("converge --ranks: this build has no MPI (-DSPHFEM_WITH_MPI=ON with OpenMPI)");
#endif
    // The FE levels run in `sphfem run --solver fem` children: no plugin, no study (exit 2 now).
    if (*solver != "sph") require_fem_plugin();
    nlohmann::json j;
    try {
      j = compare::run_convergence(*o);
    } catch (const compare::CompareError& e) {
      throw CaseError(e.what());
    }
    for (auto& [s, metrics] : j["orders"].items())
      for (const char* key : {"centreline.max_rel", "tip_history.max_rel", "field.displacement.l2_rel"})
        if (metrics.contains(key) && !metrics[key]["order"].is_null())
          fmt::print("converge: {:<11} {:<28} observed order {:.2f} ({} levels)\n", s, key,
                     metrics[key]["order"].get<double>(), metrics[key]["levels_used"].get<int>());
    for (const auto& c : j["checks"])
      fmt::print("converge: check {:<50} {:>12} {}\n", c["metric"].get<std::string>(),
                 c["value"].is_null() ? std::string("-") : fmt::format("{:.4e}", c["value"].get<double>()),
                 c["status"].get<std::string>());
    fmt::print("converge: wrote {}/convergence.json\n",
               o->out_dir.empty() ? "convergence/" + j["case"].get<std::string>() : o->out_dir);
  });
}

}  // namespace sphfem::app
