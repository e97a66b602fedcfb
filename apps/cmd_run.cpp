// sphfem run CASE.toml [--solver sph|fem] [--out DIR] [--set section.key=value]... [--max-steps N] [--threads N]
//                      [--checkpoint-interval T]
// sphfem run --restart DIR [CASE.toml] [--solver sph|fem] [--max-steps N] [--threads N]
//
// Checkpoints and restart (issue 15 items 4, 5): io/checkpoint.h, io/run_checkpoint.h. SIGINT and
// SIGTERM set a flag the run loop reads between steps: the run finishes its step, writes a
// checkpoint, a last frame and summary.json with status "interrupted", and exits 130 / 143; a second
// signal exits at once (128 + signal), leaving only whole files (every output is written atomically).
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <regex>

#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include "apps/commands.h"
#include "apps/option_checks.h"
#include "cases/memory_estimate.h"
#include "cases/scene.h"
#include "io/atomic_file.h"
#include "io/run_checkpoint.h"
#include "io/solid_recorder.h"
#include "parallel/collectives.h"
#include "parallel/mpi_env.h"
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
  double checkpoint_interval = -1.0;  ///< -1: the case's output.checkpoint_interval
  std::string restart;
  bool solver_given = false;
};

/// The signal that asked the run to stop (0: none). Written only by the handler.
volatile std::sig_atomic_t g_interrupt = 0;

extern "C" void on_interrupt(int sig)
{
  if (g_interrupt != 0) _exit(128 + sig);  // the second signal: at once (async-signal-safe)
  g_interrupt = sig;
  static const char msg[] = "\nsphfem: signal received: stopping after this step (a second one stops at once)\n";
  const ssize_t ignored = write(STDERR_FILENO, msg, sizeof(msg) - 1);
  (void)ignored;
}

void install_interrupt_handlers()
{
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // a write in progress completes
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

std::string read_file(const std::string& path)
{
  std::ifstream is(path, std::ios::binary);
  if (!is) throw CaseError(path + ": cannot be read");
  return {std::istreambuf_iterator<char>(is), std::istreambuf_iterator<char>()};
}

/// Removes the temporaries (io::temporary_name: "<file>.tmp<pid>") a killed run left in DIR: the
/// outputs themselves are whole (renamed into place), a temporary is a write that never finished.
void remove_stale_temporaries(const std::string& dir)
{
  static const std::regex tmp(R"(.*\.tmp[0-9]+)");
  std::vector<std::filesystem::path> stale;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file() && std::regex_match(e.path().filename().string(), tmp)) stale.push_back(e.path());
  for (const auto& p : stale) std::filesystem::remove(p);
}

/// --restart DIR: the solver whose checkpoint DIR holds (--solver when both do), the scene the
/// checkpoint ran (or the given case, which must resolve to it), after the build check.
Scene restart_scene(RunArgs& a, RunOptions& opt)
{
  if (!a.out.empty() && a.out != a.restart)
    throw CaseError("--restart " + a.restart + " continues in that directory: --out " + a.out + " is not allowed");
  if (!a.sets.empty()) throw CaseError("--restart: --set is not allowed (the checkpoint's case is continued)");
  if (!a.solver_given) {
    const bool sph = std::filesystem::exists(io::checkpoint_path(a.restart, "sph"));
    const bool fem = std::filesystem::exists(io::checkpoint_path(a.restart, "fem"));
    if (sph && fem)
      throw CaseError("--restart " + a.restart + ": holds checkpoints of both solvers: name one with --solver");
    a.solver = fem ? "fem" : "sph";
  }
  const io::CheckpointReader ck(io::checkpoint_path(a.restart, a.solver));
  const nlohmann::json meta = io::read_checkpoint_meta(ck);
  io::check_checkpoint_origin(ck, meta, a.solver);
  opt.case_text = meta["case_text"].get<std::string>();
  opt.overrides = meta["overrides"].get<std::vector<std::string>>();
  const std::string file = meta["case_file"].get<std::string>();
  Scene scene;
  if (!a.case_file.empty()) {  // with the checkpoint's --set overrides, it must be the same case
    try {
      scene = load_scene(a.case_file, opt.overrides);
    } catch (const CaseError& e) {
      throw CaseError(fmt::format("checkpoint {}: of another case: {} (with the checkpoint's overrides) does not read "
                                  "as the case {}: {}",
                                  ck.path(), a.case_file, file, e.what()));
    }
    io::check_checkpoint_case(ck, meta, scene);
  }
  // Read again from the text the checkpoint ran: the same parse, the same scene, bit for bit.
  CaseReader reader = CaseReader::from_string(opt.case_text, file, opt.overrides);
  scene = load_scene(reader);
  io::check_checkpoint_case(ck, meta, scene);  // the case reader of this build reads it the same way
  if (parallel::rank() == 0) remove_stale_temporaries(a.restart);  // under MPI rank 0 alone writes
  if (!opt.quiet && parallel::rank() == 0)
    fmt::print("restart: {} from {} (step {}, t = {:.6e} s)\n", a.solver, ck.path(), meta.value("step", -1L),
               meta.value("time_s", 0.0));
  return scene;
}

void run(RunArgs& a)
{
  RunOptions opt;
  opt.max_steps = a.max_steps;
  opt.threads = a.threads;
  opt.quiet = a.quiet;
  Scene scene;
  if (!a.restart.empty()) {
    opt.restart = true;
    opt.out_dir = a.restart;
    scene = restart_scene(a, opt);
  } else {
    if (a.case_file.empty()) throw CaseError("sphfem run: a case file is required (or --restart DIR)");
    scene = load_scene(a.case_file, a.sets);
    opt.case_text = read_file(a.case_file);
    opt.overrides = a.sets;
    opt.out_dir = a.out.empty() ? "out/" + scene.name : a.out;
  }
  if (scene.physics == "fluid" && a.solver != "sph")
    throw CaseError(scene.file + ": --solver " + a.solver +
                    ": fluid scenes (case.physics = \"fluid\") run with the SPH solver only");
  // Before anything is allocated: refuse (exit 2) a case that would not fit (cases/memory_estimate.h).
  const MemoryEstimate memory = preflight_memory(scene, a.solver);
  if (!a.quiet && parallel::rank() == 0) fmt::print("memory: estimated {}\n", memory.describe());
  if (parallel::size() > 1 && scene.physics == "fluid")  // issue 14 item 7: docs/scaling.md
    throw CaseError(scene.file + ": fluid scenes run on one rank only (" + parallel::describe() + " given)");
  opt.checkpoint_interval = a.checkpoint_interval >= 0.0 ? a.checkpoint_interval : scene.output.checkpoint_interval;
  opt.interrupt = &g_interrupt;
  if (a.threads > 0) omp_set_num_threads(a.threads);
  if (parallel::rank() == 0) {  // once under MPI (issue 14 item 3; every rank writes its frame pieces)
    io::make_directories(opt.out_dir);
    io::write_resolved_case(opt.out_dir, scene);
  }
  install_interrupt_handlers();
  nlohmann::json entry;
  if (scene.physics == "fluid") {
#ifdef SPHFEM_HAVE_FLUIDS
    entry = scene.dimension == 3 ? sph::fluid::run_sph_fluid<3>(scene, opt) : sph::fluid::run_sph_fluid<2>(scene, opt);
#else
    throw CaseError(scene.file + ": fluid scenes need a build with -DSPHFEM_WITH_FLUIDS=ON");
#endif
  } else if (a.solver == "sph") {
    entry = scene.dimension == 3 ? sph::run_sph_solid<3>(scene, opt) : sph::run_sph_solid<2>(scene, opt);
  } else {
    entry = run_fem_plugin(scene, opt);  // deal.II is loaded here, and only here (apps/fem_plugin.h)
  }
  if (entry.value("status", "") == "interrupted") {
    // Under MPI every rank stopped after the same step on the signal one of them received (the
    // solvers max-reduce the flag each step): the exit code is that signal's on every rank.
    const int sig = parallel::size() > 1 ? static_cast<int>(parallel::max(static_cast<double>(g_interrupt)))
                                         : static_cast<int>(g_interrupt);
    if (parallel::rank() == 0)
      fmt::print(stderr, "sphfem: {}; checkpoint {}; continue with: {}sphfem run --restart {}{}\n",
                 entry.value("error", "interrupted"), io::checkpoint_path(opt.out_dir, a.solver),
                 parallel::size() > 1 ? fmt::format("mpirun -np {} ", parallel::size()) : "", opt.out_dir,
                 a.solver == "fem" ? " --solver fem" : "");
    throw ExitWith{128 + (sig != 0 ? sig : SIGTERM)};
  }
}

}  // namespace

void add_run_command(CLI::App& app)
{
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run a case with the SPH or the finite-element solver");
  cmd->add_option("case", args->case_file, "case file (TOML); optional with --restart")->check(CLI::ExistingFile);
  auto* solver =
      cmd->add_option("--solver", args->solver, "solver")->check(CLI::IsMember({"sph", "fem"}))->capture_default_str();
  cmd->add_option("--out", args->out, "output directory (default out/<case.name>)");
  cmd->add_option("--set", args->sets, "override a case key: section.key=value (repeatable)");
  cmd->add_option("--max-steps", args->max_steps, "stop after N steps (smoke runs)")->check(non_negative_integer);
  cmd->add_option("--threads", args->threads, "OpenMP threads (default: all)")->check(positive_integer);
  cmd->add_flag("--quiet", args->quiet, "no progress lines");
  cmd->add_option("--checkpoint-interval", args->checkpoint_interval,
                  "simulated time [s] between checkpoints in DIR/<solver>/checkpoint/ (default: the case's "
                  "output.checkpoint_interval; 0: none)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--restart", args->restart,
                  "continue the run in DIR from its checkpoint (bitwise the uninterrupted run)")
      ->check(CLI::ExistingDirectory);
  cmd->callback([args, solver] {
    args->solver_given = solver->count() > 0;
    run(*args);
  });
}

}  // namespace sphfem::app
