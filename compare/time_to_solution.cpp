#include "compare/time_to_solution.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "cases/scene.h"
#include "compare/convergence.h"
#include "compare/series.h"
#include "io/atomic_file.h"
#include "io/run_info.h"

namespace sphfem::compare {

std::vector<TimeToSolutionStudy> default_time_to_solution_studies()
{
  // scripts/validate.sh: `converge_case taylor_bar 2 0.00128` (R/2.5, R/5) and
  // `converge_case oscillating_cylinder 3 0.16` (0.16, 0.08, 0.04 m).
  return {{"cases/taylor_bar/case.toml", 0.00128, 2}, {"cases/oscillating_cylinder/case.toml", 0.16, 3}};
}

TimeToSolutionStudy parse_time_to_solution_study(const std::string& text)
{
  const auto bad = [&] {
    return CompareError(fmt::format("--study '{}': expected CASE.toml:COARSEST_SPACING_M:LEVELS, e.g. "
                                    "cases/taylor_bar/case.toml:0.00128:2 (levels 1 to 8)",
                                    text));
  };
  const auto b = text.rfind(':');
  if (b == std::string::npos || b == 0) throw bad();
  const auto a = text.rfind(':', b - 1);
  if (a == std::string::npos || a == 0) throw bad();
  TimeToSolutionStudy s;
  s.case_file = text.substr(0, a);
  try {
    std::size_t used = 0;
    const std::string h = text.substr(a + 1, b - a - 1), n = text.substr(b + 1);
    s.coarsest_spacing = std::stod(h, &used);
    if (used != h.size()) throw bad();
    s.levels = std::stoi(n, &used);
    if (used != n.size()) throw bad();
  } catch (const std::logic_error&) {
    throw bad();
  }
  if (!(s.coarsest_spacing > 0) || s.levels < 1 || s.levels > 8) throw bad();
  return s;
}

std::vector<std::pair<std::string, std::string>> headline_metrics(const nlohmann::json& conv)
{
  bool wall = false;
  for (const auto& r : conv.value("runs", nlohmann::json::array()))
    wall = wall || r.value("scalars", nlohmann::json::object()).contains("final_length_m");
  if (wall)
    return {{"taylor.final_length_rel_diff", "final length, relative error"},
            {"taylor.impact_radius_rel_diff", "impact radius, relative error"},
            {"taylor.max_plastic_strain_rel_diff", "max plastic strain, relative error"}};
  return {{"tip_history.max_rel", "tip-displacement history, max / max |u_ref|"},
          {"centreline.max_rel", "centreline distance, max / L"},
          {"field.displacement.l2_rel", "displacement field, relative L2"}};
}

nlohmann::json time_to_solution_entry(const nlohmann::json& conv, const std::string& study_dir)
{
  const auto metrics = headline_metrics(conv);
  const nlohmann::json& ref = conv.at("reference");
  const int finest = conv.at("levels").get<int>() - 1;
  nlohmann::json e;
  e["case"] = conv.at("case");
  e["case_file"] = conv.at("case_file");
  e["study_dir"] = study_dir;
  e["levels"] = conv.at("levels");
  e["sets"] = conv.value("sets", nlohmann::json::array());
  e["times_s"] = conv.value("times_s", nlohmann::json::array());
  e["reference"] = {{"kind", ref.at("kind")}, {"level", finest}, {"note", ref.value("note", "")}};
  if (ref.contains("solver")) e["reference"]["solver"] = ref["solver"];
  e["metrics"] = nlohmann::json::array();
  for (const auto& [key, label] : metrics) e["metrics"].push_back({{"key", key}, {"label", label}});
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& lv : conv.at("runs")) {
    const std::string solver = lv.at("solver");
    const nlohmann::json s = io::read_json_or_empty(lv.at("dir").get<std::string>() + "/summary.json").value(solver, nlohmann::json::object());
    const double dt_min = s.value("dt_min_s", lv.value("dt_s", 0.0));
    // The largest step: dt_max_s where the run wrote it (a state-based step can grow), else the
    // first step (today's schedule only shrinks it).
    const double dt_max = s.value("dt_max_s", std::max(s.value("dt_s", 0.0), dt_min));
    const long steps = s.value("n_steps", 0L);
    const bool is_ref = lv.at("level").get<int>() == finest &&
                        (ref.at("kind") == "finest_same_solver" || ref.value("solver", "") == solver);
    nlohmann::json r = {{"solver", solver},
                        {"level", lv.at("level")},
                        {"spacing_m", lv.at("spacing_m")},
                        {"dir", lv.at("dir")},
                        {"n_nodes", lv.at("n_nodes")},
                        {"threads", lv.value("threads", 0)},
                        {"wall_s", lv.value("wall_s", 0.0)},
                        {"step_s", s.value("step_s", 0.0)},
                        {"setup_s", s.value("setup_s", 0.0)},
                        {"end_time_s", s.value("end_time_s", 0.0)},
                        {"n_steps", steps},
                        {"dt_min_s", dt_min},
                        {"dt_max_s", dt_max},
                        {"dt_mean_s", steps > 0 ? s.value("end_time_s", 0.0) / static_cast<double>(steps) : 0.0},
                        {"status", s.value("status", "")},
                        {"reused", lv.value("reused", false)},
                        {"machine", lv.value("machine", "")},
                        {"commit", lv.value("commit", "")},
                        {"is_reference", is_ref}};
    nlohmann::json errors = nlohmann::json::object();
    const nlohmann::json le = lv.value("errors", nlohmann::json::object());
    for (const auto& [key, label] : metrics)
      if (le.contains(key)) errors[key] = le[key];
    r["errors"] = errors;
    r["values"] = lv.value("scalars", nlohmann::json::object());
    runs.push_back(r);
  }
  e["runs"] = runs;
  return e;
}

nlohmann::json run_time_to_solution(const TimeToSolutionOptions& o)
{
  if (o.studies.empty()) throw CompareError("bench --time-to-solution: no study");
  nlohmann::json cases = nlohmann::json::array();
  for (const auto& st : o.studies) {
    std::vector<std::string> sets = o.sets;
    sets.push_back(fmt::format("discretisation.spacing={:.17g}", st.coarsest_spacing));
    std::string name;
    try {
      name = load_scene(st.case_file, sets).name;
    } catch (const CaseError& e) {
      throw CompareError(e.what());
    }
    ConvergeOptions c;
    c.case_file = st.case_file;
    c.levels = st.levels;
    c.solvers = o.solvers;
    c.out_dir = o.studies_dir + "/" + name;
    c.sets = sets;
    c.threads = o.threads;
    c.force = o.force;
    c.quiet = o.quiet;
    c.binary = o.binary;
    if (!o.quiet) fmt::print("time-to-solution: {} ({} levels from h = {:g} m) in {}\n", name, st.levels,
                             st.coarsest_spacing, c.out_dir);
    std::fflush(stdout);
    cases.push_back(time_to_solution_entry(run_convergence(c), c.out_dir));
  }
  nlohmann::json j;
  j["schema"] = "sphfem-time-to-solution/1";
  j["machine"] = io::machine_description();
  j["compiler"] = io::compiler_description();
  j["solvers"] = o.solvers;
  j["threads"] = o.threads;
  j["cases"] = cases;
  io::make_directories(o.out_dir);
  io::write_json_atomic(o.out_dir + "/time_to_solution.json", j);
  return j;
}

}  // namespace sphfem::compare
