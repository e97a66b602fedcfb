// sphfem score CASE RESULTS... [--reference DIR] [--out DIR] [--label NAME] [--id-array NAME] [--times t,...]
// sphfem score --source DIR/source.toml [--reference DIR] [--out DIR]
// Another code's results for a shipped case, scored with compare's metrics against our reference
// run (compare/score.h has the definitions; docs/outputs.md "External results" the formats).
// CASE: a shipped case name or a case file. Without --reference, the reference is run first at the
// case's shipped settings (`sphfem run CASE --solver fem`, the SPH solver for the dam break) into
// OUT/reference. Writes OUT/score.json and OUT/*.csv (default OUT: score/<case>). Exit 2 on bad
// or partial input, with what was expected.
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "apps/commands.h"
#include "apps/install_paths.h"
#include "cases/case_reader.h"
#include "compare/score.h"
#include "compare/case_metrics.h"
#include "compare/tolerances.h"
#include "io/atomic_file.h"
#include "io/build_info.h"

namespace sphfem::app {

namespace fs = std::filesystem;

namespace {

struct ScoreArgs {
  std::string case_arg, source, reference, reference_solver = "fem", out, label = "external", id_array;
  std::vector<std::string> results;
  std::vector<double> times;
  std::string synthetic, format = "vtp";
  double jitter = 0.1, frame_interval = 0.0;
  unsigned seed = 1;
};

/// --synthetic RUN: our SPH run resampled on a jittered cell-centred cloud (a fluid run: its fluid
/// particles with a fixed jitter each), written as a result set with its source.toml (the tests' and
/// the report's external data; compare/score.h resample_run, jitter_particles).
void make_synthetic(const ScoreArgs& a)
{
  if (a.out.empty()) throw CaseError("sphfem score --synthetic RUN: --out DIR is required");
  const compare::RunCase rc = compare::read_run_case(a.synthetic);
  const std::string pvd = a.synthetic + "/sph/frames/sph.pvd";
  // A fluid run has no mesh to resample: its particles, each with a fixed jitter (score.h).
  const bool fluid =
      compare::parse_toml_file(rc.file, "the run's resolved case")["case"]["physics"].value_or(std::string()) == "fluid";
  auto s = fluid ? compare::jitter_particles(pvd, rc.spacing, a.jitter, a.seed)
                 : compare::resample_run(pvd, rc.spacing, a.jitter, a.seed);
  if (a.frame_interval > 0) {  // keep the frames at multiples of the interval (smaller files)
    std::vector<compare::Frame> keep;
    for (auto& f : s.frames) {
      const double k = f.time / a.frame_interval;
      if (std::abs(k - std::round(k)) < 1e-6) keep.push_back(std::move(f));
    }
    s.frames = std::move(keep);
  }
  const std::string path = compare::write_particle_series(s, a.out, a.format);
  io::write_text_atomic(a.out + "/source.toml",
                        fmt::format("# Synthetic external result set made by sphfem score --synthetic (issue 16).\n"
                                    "[source]\ncode = \"{}\"\nversion = \"{}\"\n"
                                    "settings = \"sphfem SPH run {} {} {} m, jitter {} h, seed {}\"\nresults = "
                                    "[\"{}\"]\ncase = \"{}\"\n",
                                    a.label, io::build_info().commit, a.synthetic,
                                    fluid ? "fluid particles, each offset once by a random jitter of spacing"
                                          : "resampled on a cell-centred lattice of spacing",
                                    rc.spacing, a.jitter, a.seed,
                                    fs::path(path).filename().string(), rc.name));
  fmt::print("score: wrote {} ({} particles, {} frames) and {}/source.toml\n", path, s.frames.front().size(),
             s.frames.size(), a.out);
}

/// source.toml: [source] code, version, settings (text), results (files relative to its folder),
/// and optional case (default: the folder's name) and id_array. Unknown keys are errors.
void read_source(ScoreArgs& a)
{
  const toml::table t = compare::parse_toml_file(a.source, "an external result set's source.toml");
  const fs::path dir = fs::path(a.source).parent_path();
  const toml::table* s = t["source"].as_table();
  if (!s || t.size() != 1) throw CaseError(a.source + ": expected exactly one table [source] (docs/outputs.md)");
  for (const auto& [k, v] : *s)
    if (k != "code" && k != "version" && k != "settings" && k != "results" && k != "case" && k != "id_array")
      throw CaseError(fmt::format("{}: [source] unknown key '{}' (expected code, version, settings, results, case, "
                                  "id_array)",
                                  a.source, k.str()));
  for (const char* k : {"code", "version", "settings"})
    if (!(*s)[k].is_string()) throw CaseError(fmt::format("{}: [source] {} = \"...\" is required (a string)", a.source, k));
  a.label = (*s)["code"].value_or(std::string());
  const toml::array* r = (*s)["results"].as_array();
  if (!r || r->empty())
    throw CaseError(a.source + ": [source] results = [\"file.pvd\"] is required (files relative to its folder)");
  a.results.clear();
  for (const auto& f : *r) a.results.push_back((dir / f.value_or(std::string())).string());
  if (a.case_arg.empty())
    a.case_arg = (*s)["case"].value_or(fs::absolute(dir).lexically_normal().filename().string());
  if (a.id_array.empty()) a.id_array = (*s)["id_array"].value_or(std::string());
  if (a.out.empty()) a.out = (dir / "score").string();
}

std::string case_file(const std::string& arg)
{
  if (fs::exists(arg) && fs::is_regular_file(arg)) return arg;
  const fs::path f = data_dir() / "cases" / arg / "case.toml";
  if (!fs::exists(f)) throw CaseError(fmt::format("case '{}': neither a case file nor a shipped case ({} not found)", arg, f.string()));
  return f.string();
}

void score(ScoreArgs a)
{
  if (!a.synthetic.empty()) return make_synthetic(a);
  if (!a.source.empty()) read_source(a);
  if (a.case_arg.empty()) throw CaseError("sphfem score: CASE is required (or --source DIR/source.toml)");
  if (a.results.empty()) throw CaseError("sphfem score: RESULTS are required (a .pvd, a .csv, or .vtu/.vtp files)");
  const std::string file = case_file(a.case_arg);
  const std::string name = fs::path(file).parent_path().filename().string();
  if (a.out.empty()) a.out = "score/" + name;
  compare::ParticleSeries series;
  try {
    series = compare::read_particle_series(a.results, a.id_array);
  } catch (const compare::CompareError& e) {
    throw CaseError(e.what());
  }
  std::string ref = a.reference;
  if (ref.empty()) {
    ref = a.out + "/reference";
    const bool fluid = toml::parse_file(file)["case"]["physics"].value_or(std::string()) == "fluid";
    fmt::print("score: no --reference: running {} ({}) into {}\n", file, fluid ? "sph" : "fem", ref);
    if (run_program({executable_path().string(), "run", file, "--solver", fluid ? "sph" : "fem", "--out", ref,
                     "--quiet"}) != 0)
      throw std::runtime_error("the reference run failed (see above)");
  }
  compare::ScoreOptions o;
  o.reference_dir = ref;
  o.label = a.label;
  o.reference_solver = a.reference_solver;
  o.times = a.times;
  nlohmann::json j;
  try {
    j = compare::score_series(series, o);
  } catch (const compare::CompareError& e) {
    throw CaseError(e.what());
  }
  if (!a.source.empty()) {
    const toml::table t = toml::parse_file(a.source);
    j["source_toml"] = a.source;
    for (const char* k : {"code", "version", "settings"}) j["external"][k] = t["source"][k].value_or(std::string());
  }
  compare::write_score(j, a.out);
  fmt::print("score: {} ({} particles, {} frames) against {}: {}\n", a.label, j["particles"].get<long>(),
             j["frames"].get<long>(), ref, a.out + "/score.json");
  for (const auto& [k, v] : j["scalars"].items())
    if (k.find('@') == std::string::npos && v.is_number()) fmt::print("score:   {:<40} {:.4e}\n", k, v.get<double>());
}

}  // namespace

void add_score_command(CLI::App& app)
{
  auto a = std::make_shared<ScoreArgs>();
  CLI::App* cmd = app.add_subcommand("score", "Score another code's results for a shipped case against our FE reference");
  cmd->add_option("case", a->case_arg, "shipped case name (oscillating_cylinder, taylor_bar, dam_break_2d) or case file");
  cmd->add_option("results", a->results, "a .pvd series, a .csv of particle positions, or .vtu/.vtp files");
  cmd->add_option("--source", a->source, "source.toml of a result set (code, version, settings, results)");
  cmd->add_option("--reference", a->reference, "our run directory of the case (fem/ for solids, sph/ for the dam "
                                               "break); default: run it into OUT/reference");
  cmd->add_option("--reference-solver", a->reference_solver, "the reference run's solver folder (solids)")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "output directory (default score/<case>, with --source DIR/score)");
  cmd->add_option("--label", a->label, "the code's name in tables")->capture_default_str();
  cmd->add_option("--id-array", a->id_array, "point array of particle ids (default: node_id, id, particle_id, ids)");
  cmd->add_option("--times", a->times, "centreline / field times [s] (default: the case's compare times)")->delimiter(',');
  cmd->add_option("--synthetic", a->synthetic, "write a synthetic result set from our run RUN (its sph/) to --out")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--format", a->format, "--synthetic: vtu, vtp or csv")->capture_default_str();
  cmd->add_option("--jitter", a->jitter, "--synthetic: random offset of each point, fraction of h")->capture_default_str();
  cmd->add_option("--frame-interval", a->frame_interval, "--synthetic: keep frames at multiples of this time [s]");
  cmd->add_option("--seed", a->seed, "--synthetic: random seed")->capture_default_str();
  cmd->callback([a] {
    try {
      score(*a);
    } catch (const compare::CompareError& e) {
      throw CaseError(e.what());
    }
  });
}

}  // namespace sphfem::app
