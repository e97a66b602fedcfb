// sphfem bench: end-to-end timings at two resolutions and 1 and 2 threads (issue 7):
//   sph    total-Lagrangian solid, ns per particle-step  (solid case, default the oscillating cylinder)
//   fem    deal.II reference, ns per element-step         (the same solid case and node set)
//   fluid  weakly compressible fluid, ns per fluid-particle-step, neighbour search included
//          (fluid case, default the 3-D dam break past a cylinder)
// with peak resident memory per particle / node from the two sizes (the fixed part of the process
// cancels) and the parallel efficiency t1 / (2 t2), printed with the machine and compiler and
// written as JSON (outputs/bench/bench.json).
//
// Each configuration runs in its own child process (`sphfem run ... --quiet`), so peak RSS and
// thread pools are per configuration, `--repeat` times: the fastest run is the timing (on a
// shared or virtualised machine the slower runs measure the neighbours), all runs are in the JSON.
//
// `--time-to-solution` measures whole runs instead (issue 13 item 4, compare/time_to_solution.h):
// the Taylor bar and the oscillating cylinder at the levels of their convergence studies on both
// solvers, wall time to time.end, steps, step range and the headline errors against the study's
// reference (outputs/bench/time_to_solution.json; runs already done are reused).
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "apps/fem_plugin.h"
#include "apps/install_paths.h"
#include "cases/case_reader.h"
#include "compare/series.h"
#include "compare/time_to_solution.h"
#include "apps/option_checks.h"
#include "cases/memory_estimate.h"
#include "cases/scene.h"
#include "io/atomic_file.h"
#include "io/run_info.h"

namespace sphfem::app {

namespace {

struct BenchArgs {
  std::string case_file = "cases/oscillating_cylinder/case.toml";
  std::vector<double> spacings = {0.08, 0.04};
  std::string fluid_case = "cases/dam_break_cylinder/case.toml";
  std::vector<double> fluid_spacings = {0.025, 0.02};
  std::vector<int> threads = {1, 2};
  std::vector<std::string> solvers = {"sph", "fem", "fluid"};
  long steps = 200;
  int repeat = 3;
  std::string out = "outputs/bench";
  std::vector<std::string> sets;
  // --time-to-solution (issue 13 item 4; compare/time_to_solution.h)
  bool time_to_solution = false;
  std::vector<std::string> studies;  ///< CASE:SPACING:LEVELS; default: validate.sh's convergence studies
  std::string studies_dir;           ///< default <out>/tts
  bool force = false;
  bool targets = false;  ///< --targets: the named configurations of issue 13 item 3 instead
};

/// What each solver is timed on and in which unit.
struct SolverBench {
  std::string case_file;
  std::vector<double> spacings;
  std::string run_solver;  ///< --solver of `sphfem run`
  std::string unit;        ///< "particle-step", "element-step", "fluid-particle-step"
  std::string ns_key;      ///< the summary.json key of the timing
  std::string size_key;    ///< the summary.json key of the count the memory is divided by
};

SolverBench solver_bench(const BenchArgs& a, const std::string& solver)
{
  if (solver == "fem") return {a.case_file, a.spacings, "fem", "element-step", "ns_per_element_step", "n_nodes"};
  if (solver == "fluid")
    return {a.fluid_case, a.fluid_spacings, "sph", "fluid-particle-step", "ns_per_fluid_particle_step", "n_fluid"};
  return {a.case_file, a.spacings, "sph", "particle-step", "ns_per_node_step", "n_nodes"};
}

bool solver_built(const std::string& solver)
{
  if (solver == "fem") return !find_fem_plugin().empty();  // the plugin `run --solver fem` would open
#ifndef SPHFEM_HAVE_FLUIDS
  if (solver == "fluid") return false;
#endif
  return true;
}

std::string self_executable()
{
  return std::filesystem::read_symlink("/proc/self/exe").string();
}

/// One child run; returns the solver's summary.json entry.
nlohmann::json run_once(const std::string& exe, const BenchArgs& a, const SolverBench& sb, const std::string& dir,
                        double h, int threads, const std::vector<std::string>& extra_sets = {})
{
  std::string cmd = fmt::format("OMP_NUM_THREADS={} '{}' run '{}' --solver {} --out '{}' --quiet --threads {} "
                                "--max-steps {} --set discretisation.spacing={} --set output.vtu=false",
                                threads, exe, sb.case_file, sb.run_solver, dir, threads, a.steps, h);
  if (sb.case_file == a.case_file)
    for (const auto& s : a.sets) cmd += fmt::format(" --set '{}'", s);
  for (const auto& s : extra_sets) cmd += fmt::format(" --set '{}'", s);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) throw std::runtime_error(fmt::format("bench: run failed ({}): {}", rc, cmd));
  return io::read_json_or_empty(dir + "/summary.json")[sb.run_solver];
}

/// The memory preflight of `sphfem run` (cases/memory_estimate.h) for the finest spacing, before
/// any run is timed: a size that would not fit is refused (exit 2) up front.
void preflight_finest(const BenchArgs& a, const SolverBench& sb)
{
  if (sb.spacings.empty()) return;
  std::vector<std::string> sets;
  if (sb.case_file == a.case_file) sets = a.sets;
  sets.push_back(fmt::format("discretisation.spacing={:.17g}", *std::min_element(sb.spacings.begin(), sb.spacings.end())));
  preflight_memory(load_scene(sb.case_file, sets), sb.run_solver);
}

void bench(const BenchArgs& a)
{
  const std::string exe = self_executable();
  io::make_directories(a.out);
  nlohmann::json runs = nlohmann::json::array();
  const char* wait_policy = std::getenv("OMP_WAIT_POLICY");
  fmt::print("sphfem bench on {} ({}), OMP_WAIT_POLICY={}, fastest of {} runs of {} steps\n",
             io::machine_description(), io::compiler_description(), wait_policy ? wait_policy : "(default)", a.repeat,
             a.steps);
  fmt::print("{:<6} {:>9} {:>8} {:>8} {:>7} {:>10} {:>20} {:>10} {:>8}\n", "solver", "spacing_m", "nodes", "units",
             "threads", "ns/unit", "unit", "peak_MB", "wall_s");
  for (const auto& solver : a.solvers) {
    if (!solver_built(solver)) {
      fmt::print("{}: skipped (not in this build)\n", solver);
      continue;
    }
    const SolverBench sb = solver_bench(a, solver);
    preflight_finest(a, sb);
    for (double h : sb.spacings)
      for (int t : a.threads) {
        const std::string dir = fmt::format("{}/{}_h{}_t{}", a.out, solver, h, t);
        std::vector<double> all;
        nlohmann::json best;
        double rss = 0.0;
        for (int rep = 0; rep < a.repeat; ++rep) {
          const nlohmann::json s = run_once(exe, a, sb, dir, h, t);
          const double ns = s.value(sb.ns_key, 0.0);
          all.push_back(ns);
          rss = std::max(rss, s.value("peak_rss_bytes", 0.0));
          if (best.is_null() || ns < best.value(sb.ns_key, 0.0)) best = s;
        }
        nlohmann::json r;
        r["solver"] = solver;
        r["case"] = sb.case_file;
        r["spacing_m"] = h;
        r["threads"] = t;
        r["n_nodes"] = best["n_nodes"];
        r["n_units"] = solver == "fem" ? best.value("n_elements", 0L) : best.value(sb.size_key, 0L);
        r["memory_count"] = best.value(sb.size_key, 0L);
        r["n_steps"] = best["n_steps"];
        r["neighbours_mean"] = best.value("neighbours_mean", 0.0);
        r["wall_s"] = best["wall_s"];
        r["peak_rss_bytes"] = rss;
        r["unit"] = sb.unit;
        r["ns_per_unit_step"] = best.value(sb.ns_key, 0.0);
        r["ns_per_unit_step_all_runs"] = all;
        if (solver == "fluid") r["ns_per_particle_step"] = best.value("ns_per_particle_step", 0.0);
        fmt::print("{:<6} {:>9.4g} {:>8} {:>8} {:>7} {:>10.1f} {:>20} {:>10.1f} {:>8.2f}\n", solver, h,
                   r["n_nodes"].get<long>(), r["n_units"].get<long>(), t, r["ns_per_unit_step"].get<double>(),
                   sb.unit, rss / 1e6, r["wall_s"].get<double>());
        runs.push_back(r);
      }
  }
  // The fluid's named configuration against its target (issue 13 item 3: the shipped 3-D dam break at
  // the two bench spacings, 2 threads, fastest run, neighbour search included).
  constexpr double kFluidTargetNs = 250.0;
  for (const auto& r : runs)
    if (r["solver"] == "fluid" && r["threads"] == 2)
      fmt::print("fluid: {} at spacing {} m, 2 threads: {:.1f} ns per fluid particle-step (target <= {:.0f}, {})\n",
                 r["case"].get<std::string>(), r["spacing_m"].get<double>(), r["ns_per_unit_step"].get<double>(),
                 kFluidTargetNs, r["ns_per_unit_step"].get<double>() <= kFluidTargetNs ? "met" : "not met");
  // Derived: memory per particle / node from the two sizes, parallel efficiency t1 / (2 t2).
  nlohmann::json derived = nlohmann::json::array();
  for (const auto& solver : a.solvers)
    for (int t : a.threads) {
      std::vector<nlohmann::json> same;
      for (const auto& r : runs)
        if (r["solver"] == solver && r["threads"] == t) same.push_back(r);
      if (same.size() < 2) continue;
      const auto& s0 = same.front();
      const auto& s1 = same.back();
      const double dm = s1["peak_rss_bytes"].get<double>() - s0["peak_rss_bytes"].get<double>();
      const double dn = s1["memory_count"].get<double>() - s0["memory_count"].get<double>();
      const std::string per = solver == "fluid" ? "fluid_particle" : solver == "fem" ? "node" : "particle";
      nlohmann::json d = {{"solver", solver}, {"threads", t}, {"bytes_per_" + per, dm / dn}};
      std::string also;
      if (solver == "fluid") {  // the wall particles grow with the tank's surface: per particle of either kind too
        const double dp = s1["n_nodes"].get<double>() - s0["n_nodes"].get<double>();
        d["bytes_per_particle"] = dm / dp;
        also = fmt::format(", {:.0f} bytes per particle (fluid and wall)", dm / dp);
      }
      derived.push_back(d);
      fmt::print("{}: peak memory per {} (from the two sizes, {} threads): {:.0f} bytes{}\n", solver,
                 per == "fluid_particle" ? "fluid particle" : per, t, dm / dn, also);
    }
  for (const auto& r1 : runs)
    if (r1["threads"] == 1)
      for (const auto& r2 : runs)
        if (r2["threads"] == 2 && r2["solver"] == r1["solver"] && r2["spacing_m"] == r1["spacing_m"]) {
          const double e = r1["ns_per_unit_step"].get<double>() / (2 * r2["ns_per_unit_step"].get<double>());
          derived.push_back({{"solver", r1["solver"]}, {"spacing_m", r1["spacing_m"]}, {"parallel_efficiency_2", e}});
          fmt::print("{}: parallel efficiency at 2 threads, spacing {}: {:.0f} %\n", r1["solver"].get<std::string>(),
                     r1["spacing_m"].get<double>(), 100 * e);
        }
  nlohmann::json j;
  j["machine"] = io::machine_description();
  j["compiler"] = io::compiler_description();
  j["omp_wait_policy"] = wait_policy ? wait_policy : "";
  j["case"] = a.case_file;
  j["fluid_case"] = a.fluid_case;
  j["steps"] = a.steps;
  j["repeat"] = a.repeat;
  j["runs"] = runs;
  j["derived"] = derived;
  io::write_json_atomic(a.out + "/bench.json", j);
  fmt::print("bench: wrote {}/bench.json\n", a.out);
}

/// `sphfem bench --time-to-solution`: the studies' runs (reused when done), each run's wall time to
/// time.end, steps, step range and headline errors -> <out>/time_to_solution.json.
void time_to_solution(const BenchArgs& a)
{
  compare::TimeToSolutionOptions o;
  for (const auto& s : a.studies) o.studies.push_back(compare::parse_time_to_solution_study(s));
  if (o.studies.empty()) o.studies = compare::default_time_to_solution_studies();
  for (auto& st : o.studies) st.case_file = shipped_case_path(st.case_file);
  o.solvers.clear();
  for (const char* s : {"sph", "fem"})
    if (std::find(a.solvers.begin(), a.solvers.end(), s) != a.solvers.end()) {
      if (solver_built(s))
        o.solvers.push_back(s);
      else
        fmt::print("time-to-solution: {} skipped (no FE reference plugin in this build)\n", s);
    }
  if (o.solvers.empty()) throw CaseError("bench --time-to-solution: --solvers names neither sph nor fem");
  o.studies_dir = a.studies_dir.empty() ? a.out + "/tts" : a.studies_dir;
  o.out_dir = a.out;
  o.sets = a.sets;
  o.threads = *std::max_element(a.threads.begin(), a.threads.end());  // the most threads of --threads
  o.force = a.force;
  o.binary = self_executable();
  const nlohmann::json j = compare::run_time_to_solution(o);
  fmt::print("{:<22} {:<4} {:>10} {:>7} {:>9} {:>8} {:>21}  {}\n", "case", "run", "spacing_m", "nodes", "wall_s",
             "steps", "dt range (s)", "errors against the reference");
  for (const auto& c : j["cases"]) {
    for (const auto& r : c["runs"]) {
      std::string errs;
      for (const auto& m : c["metrics"]) {
        const std::string key = m["key"];
        if (r["errors"].contains(key)) errs += fmt::format(" {}={:.3e}", key, r["errors"][key].get<double>());
      }
      if (r["is_reference"].get<bool>()) errs = " (reference)";
      fmt::print("{:<22} {:<4} {:>10.4g} {:>7} {:>9.2f} {:>8} {:>10.3e}-{:<10.3e} {}\n", c["case"].get<std::string>(),
                 r["solver"].get<std::string>(), r["spacing_m"].get<double>(), r["n_nodes"].get<long>(),
                 r["wall_s"].get<double>(), r["n_steps"].get<long>(), r["dt_min_s"].get<double>(),
                 r["dt_max_s"].get<double>(), errs);
    }
  }
  fmt::print("bench: wrote {}/time_to_solution.json\n", a.out);
}

/// The named per-step configurations of issue 13 item 3 and their targets (2 threads, fastest of
/// --repeat runs of --steps steps): what a change to the step's speed is judged on.
struct TargetConfig {
  std::string name, solver, case_file;
  double spacing;
  std::vector<std::string> sets;
  double target_ns;
};

void bench_targets(const BenchArgs& a)
{
  const std::vector<TargetConfig> configs = {
      {"TL-SPH neo-Hookean, cylinder 0.04 m, sph.smoothing_ratio = 1.2", "sph",
       "cases/oscillating_cylinder/case.toml", 0.04, {"sph.smoothing_ratio=1.2"}, 100.0},
      {"TL-SPH J2, Taylor bar R/5 (shipped)", "sph", "cases/taylor_bar/case.toml", 0.00064, {}, 150.0},
      {"FE neo-Hookean, cylinder 0.04 m", "fem", "cases/oscillating_cylinder/case.toml", 0.04, {}, 250.0},
  };
  const std::string exe = self_executable();
  io::make_directories(a.out);
  fmt::print("sphfem bench --targets on {} ({}), 2 threads, fastest of {} runs of {} steps\n",
             io::machine_description(), io::compiler_description(), a.repeat, a.steps);
  fmt::print("{:<62} {:>8} {:>6} {:>10} {:>10} {:>6}\n", "configuration", "units", "nbrs", "ns/unit", "target",
             "met");
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const TargetConfig& c = configs[i];
    if (!solver_built(c.solver)) {
      fmt::print("{}: skipped (not in this build)\n", c.name);
      continue;
    }
    BenchArgs ca = a;
    ca.case_file = shipped_case_path(c.case_file);
    ca.sets.clear();
    SolverBench sb = solver_bench(ca, c.solver);
    const std::string dir = fmt::format("{}/target{}", a.out, i);
    std::vector<double> all;
    nlohmann::json best;
    for (int rep = 0; rep < a.repeat; ++rep) {
      const nlohmann::json s = run_once(exe, ca, sb, dir, c.spacing, 2, c.sets);
      all.push_back(s.value(sb.ns_key, 0.0));
      if (best.is_null() || all.back() < best.value(sb.ns_key, 0.0)) best = s;
    }
    const double ns = best.value(sb.ns_key, 0.0);
    const long units = c.solver == "fem" ? best.value("n_elements", 0L) : best.value("n_nodes", 0L);
    fmt::print("{:<62} {:>8} {:>6.1f} {:>10.1f} {:>10.0f} {:>6}\n", c.name, units, best.value("neighbours_mean", 0.0),
               ns, c.target_ns, ns <= c.target_ns ? "yes" : "no");
    rows.push_back({{"configuration", c.name}, {"solver", c.solver}, {"case", c.case_file}, {"spacing_m", c.spacing},
                    {"sets", c.sets}, {"threads", 2}, {"units", units}, {"unit", sb.unit},
                    {"neighbours_mean", best.value("neighbours_mean", 0.0)}, {"ns_per_unit_step", ns},
                    {"ns_per_unit_step_all_runs", all}, {"cpu_ns_per_unit_step", best.value("cpu_" + sb.ns_key, 0.0)},
                    {"target_ns", c.target_ns}, {"met", ns <= c.target_ns}});
  }
  nlohmann::json j;
  j["machine"] = io::machine_description();
  j["compiler"] = io::compiler_description();
  j["steps"] = a.steps;
  j["repeat"] = a.repeat;
  j["targets"] = rows;
  io::write_json_atomic(a.out + "/bench_targets.json", j);
  fmt::print("bench: wrote {}/bench_targets.json\n", a.out);
}

}  // namespace

void add_bench_command(CLI::App& app)
{
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "End-to-end timings and memory per particle / node at two sizes, 1 and 2 threads (sph, fem, fluid)");
  cmd->add_option("--case", args->case_file, "solid case file (sph, fem)")->check(CLI::ExistingFile)->capture_default_str();
  cmd->add_option("--spacings", args->spacings, "solid node spacings [m]")->delimiter(',')->check(positive_length)->capture_default_str();
  cmd->add_option("--fluid-case", args->fluid_case, "fluid case file")->check(CLI::ExistingFile)->capture_default_str();
  cmd->add_option("--fluid-spacings", args->fluid_spacings, "fluid particle spacings [m]")
      ->delimiter(',')
      ->check(positive_length)
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "thread counts")->delimiter(',')->check(positive_integer)->capture_default_str();
  cmd->add_option("--solvers", args->solvers, "solvers")
      ->delimiter(',')
      ->check(CLI::IsMember({"sph", "fem", "fluid"}))
      ->capture_default_str();
  cmd->add_option("--steps", args->steps, "steps per run")->check(positive_integer)->capture_default_str();
  cmd->add_option("--repeat", args->repeat, "runs per configuration (the fastest is reported)")
      ->check(positive_integer)
      ->capture_default_str();
  cmd->add_option("--out", args->out, "output directory")->capture_default_str();
  cmd->add_option("--set", args->sets, "override a solid-case key for every sph / fem run (repeatable)");
  cmd->add_flag("--time-to-solution", args->time_to_solution,
                "instead: wall time, steps and headline errors of whole runs at the studies' levels, both solvers "
                "(outputs/bench/time_to_solution.json)");
  cmd->add_option("--study", args->studies,
                  "time-to-solution study CASE.toml:COARSEST_SPACING_M:LEVELS (repeatable; default the Taylor bar "
                  "R/2.5-R/5 and the cylinder 0.16-0.04 m of make validate)");
  cmd->add_option("--studies", args->studies_dir, "time-to-solution study directory (default <out>/tts)");
  cmd->add_flag("--force", args->force, "time-to-solution: rerun levels already done");
  cmd->add_flag("--targets", args->targets,
                "instead: only the named per-step configurations of issue 13 item 3 against their targets (2 threads)");
  cmd->callback([args] {
    // The default cases are named relative to the data directory: found from an install too.
    args->case_file = shipped_case_path(args->case_file);
    args->fluid_case = shipped_case_path(args->fluid_case);
    if (args->time_to_solution) {
      try {
        time_to_solution(*args);
      } catch (const compare::CompareError& e) {
        throw CaseError(e.what());
      }
    } else if (args->targets) {
      bench_targets(*args);
    } else {
      bench(*args);
    }
  });
}

}  // namespace sphfem::app
