// sphfem run CASE.toml [--solver sph|fem] [--out DIR] [--set section.key=value]... [--max-steps N] [--threads N]
#include <memory>

#include <fmt/format.h>
#include <omp.h>

#include "apps/commands.h"
#include "apps/option_checks.h"
#include "cases/memory_estimate.h"
#include "cases/scene.h"
#include "io/atomic_file.h"
#include "io/solid_recorder.h"
#ifdef SPHFEM_HAVE_FLUIDS
#include "sph/fluid/fluid_solver.h"
#endif
#include "apps/fem_plugin.h"
#include "sph/total_lagrangian.h"

namespace sphfem::app {

namespace {

struct RunArgs {
  std::string case_file;
  std::string solver = "sph";
  std::string out;
  std::vector<std::string> sets;
  long max_steps = -1;
  int threads = 0;
  bool quiet = false;
};

void run(const RunArgs& a)
{
  const Scene scene = load_scene(a.case_file, a.sets);
  if (scene.physics == "fluid" && a.solver != "sph")
    throw CaseError(scene.file + ": --solver " + a.solver +
                    ": fluid scenes (case.physics = \"fluid\") run with the SPH solver only");
  // Before anything is allocated: refuse (exit 2) a case that would not fit (cases/memory_estimate.h).
  const MemoryEstimate memory = preflight_memory(scene, a.solver);
  if (!a.quiet) fmt::print("memory: estimated {}\n", memory.describe());
  RunOptions opt;
  opt.out_dir = a.out.empty() ? "out/" + scene.name : a.out;
  opt.max_steps = a.max_steps;
  opt.threads = a.threads;
  opt.quiet = a.quiet;
  if (a.threads > 0) omp_set_num_threads(a.threads);
  io::make_directories(opt.out_dir);
  io::write_resolved_case(opt.out_dir, scene);
  if (scene.physics == "fluid") {
#ifdef SPHFEM_HAVE_FLUIDS
    if (scene.dimension == 3)
      sph::fluid::run_sph_fluid<3>(scene, opt);
    else
      sph::fluid::run_sph_fluid<2>(scene, opt);
    return;
#else
    throw CaseError(scene.file + ": fluid scenes need a build with -DSPHFEM_WITH_FLUIDS=ON");
#endif
  }
  if (a.solver == "sph") {
    if (scene.dimension == 3)
      sph::run_sph_solid<3>(scene, opt);
    else
      sph::run_sph_solid<2>(scene, opt);
  } else {
    run_fem_plugin(scene, opt);  // deal.II is loaded here, and only here (apps/fem_plugin.h)
  }
}

}  // namespace

void add_run_command(CLI::App& app)
{
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run a case with the SPH or the finite-element solver");
  cmd->add_option("case", args->case_file, "case file (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--solver", args->solver, "solver")->check(CLI::IsMember({"sph", "fem"}))->capture_default_str();
  cmd->add_option("--out", args->out, "output directory (default out/<case.name>)");
  cmd->add_option("--set", args->sets, "override a case key: section.key=value (repeatable)");
  cmd->add_option("--max-steps", args->max_steps, "stop after N steps (smoke runs)")->check(non_negative_integer);
  cmd->add_option("--threads", args->threads, "OpenMP threads (default: all)")->check(positive_integer);
  cmd->add_flag("--quiet", args->quiet, "no progress lines");
  cmd->callback([args] { run(*args); });
}

}  // namespace sphfem::app
