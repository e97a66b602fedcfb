#include "compare/convergence.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <fstream>
#include <set>
#include <sstream>

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <fmt/format.h>

#include "cases/memory_estimate.h"
#include "cases/scene.h"
#include "compare/case_metrics.h"
#include "compare/compare_runs.h"
#include "compare/tolerances.h"
#include "io/atomic_file.h"

extern char** environ;

namespace sphfem::compare {

namespace fs = std::filesystem;

OrderFit fit_order(const std::vector<double>& h, const std::vector<double>& e, int finest)
{
  std::vector<std::pair<double, double>> pts;
  for (std::size_t i = 0; i < h.size() && i < e.size(); ++i)
    if (h[i] > 0 && std::isfinite(e[i]) && e[i] > 0) pts.emplace_back(h[i], e[i]);
  std::sort(pts.begin(), pts.end());  // smallest h first
  if (static_cast<int>(pts.size()) > finest) pts.resize(finest);
  OrderFit f;
  f.levels_used = static_cast<int>(pts.size());
  if (pts.size() < 2) return f;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(pts.size());
  for (const auto& [hh, ee] : pts) {
    const double x = std::log(hh), y = std::log(ee);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double den = n * sxx - sx * sx;
  if (den <= 0) return f;
  f.order = (n * sxy - sx * sy) / den;
  f.valid = true;
  return f;
}

Richardson richardson(const std::vector<double>& h, const std::vector<double>& f)
{
  Richardson r;
  std::vector<std::pair<double, double>> pts;
  for (std::size_t i = 0; i < h.size() && i < f.size(); ++i)
    if (std::isfinite(f[i])) pts.emplace_back(h[i], f[i]);
  std::sort(pts.begin(), pts.end(), [](auto& a, auto& b) { return a.first > b.first; });  // coarse first
  if (pts.size() < 3) {
    r.note = "needs three levels";
    if (!pts.empty()) r.finest = pts.back().second;
    return r;
  }
  const auto n = pts.size();
  const double h1 = pts[n - 3].first, h2 = pts[n - 2].first, h3 = pts[n - 1].first;
  const double f1 = pts[n - 3].second, f2 = pts[n - 2].second, f3 = pts[n - 1].second;
  r.finest = f3;
  const double ratio = h1 / h2;
  if (std::abs(h2 / h3 - ratio) > 1e-6 * ratio) {
    r.note = "refinement ratio not constant";
    return r;
  }
  const double d12 = f1 - f2, d23 = f2 - f3;
  if (d23 == 0.0) {
    r.note = "finest two levels equal";
    r.extrapolated = f3;
    return r;
  }
  if (d12 / d23 <= 0.0) {
    r.note = "oscillatory convergence (differences change sign)";
    return r;
  }
  r.order = std::log(d12 / d23) / std::log(ratio);
  if (!(r.order > 0.0)) {
    r.note = "diverging (differences grow with refinement)";
    return r;
  }
  r.extrapolated = f3 + (f3 - f2) / (std::pow(ratio, r.order) - 1.0);
  r.valid = true;
  return r;
}

namespace {

struct RunRecord {
  std::string solver;
  int level = 0;
  double spacing = 0.0;
  std::string dir;
  nlohmann::json summary;
  double process_s = 0.0;
  bool reused = false;
};

/// A `sphfem run` child of the study: started by start_run, reaped by wait_any_run.
struct Child {
  pid_t pid = 0;
  std::string solver, log;
  double spacing = 0.0;
  std::chrono::steady_clock::time_point start;
};

/// The argument vector of one level's run: `sphfem run ...`, or under --ranks R
/// `<mpiexec words> -np R sphfem run ...` (issue 14 item 6).
std::vector<std::string> run_command(const ConvergeOptions& o, const std::string& solver, double h,
                                     const std::string& dir)
{
  std::vector<std::string> args;
  if (o.ranks > 0) {
    std::istringstream words(o.mpiexec);
    for (std::string w; words >> w;) args.push_back(w);
    if (args.empty()) throw CompareError("converge: --mpiexec is empty");
    args.push_back("-np");
    args.push_back(std::to_string(o.ranks));
  }
  for (const std::string& a : {o.binary, std::string("run"), o.case_file, std::string("--solver"), solver,
                               std::string("--out"), dir, std::string("--quiet")})
    args.push_back(a);
  for (const auto& s : o.sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  args.push_back("--set");
  args.push_back(fmt::format("discretisation.spacing={:.17g}", h));
  if (o.threads > 0) {
    args.push_back("--threads");
    args.push_back(std::to_string(o.threads));
  }
  return args;
}

Child start_run(const ConvergeOptions& o, const std::string& solver, double h, const std::string& dir)
{
  std::vector<std::string> args = run_command(o, solver, h, dir);
  io::make_directories(dir);
  Child c;
  c.solver = solver;
  c.spacing = h;
  c.log = fmt::format("{}/{}.log", dir, solver);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, c.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  c.start = std::chrono::steady_clock::now();
  const int rc = posix_spawnp(&c.pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error(fmt::format("cannot start '{}': {}", args[0], std::strerror(rc)));
  return c;
}

/// Waits for one of `running` to end; removes it and returns it with its wall time and whether it
/// succeeded (exit 0), the failure message otherwise.
struct Finished {
  Child child;
  double seconds = 0.0;
  std::string error;
};
Finished wait_any_run(std::vector<Child>& running)
{
  for (;;) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) throw std::runtime_error(fmt::format("converge: waitpid: {}", std::strerror(errno)));
    const auto it = std::find_if(running.begin(), running.end(), [pid](const Child& c) { return c.pid == pid; });
    if (it == running.end()) continue;  // not one of the study's runs
    Finished f;
    f.child = *it;
    running.erase(it);
    f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - f.child.start).count();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
      f.error = fmt::format("converge: {} run at spacing {:.6g} m failed (exit {}); see {}", f.child.solver,
                            f.child.spacing, WIFEXITED(status) ? WEXITSTATUS(status) : -1, f.child.log);
    return f;
  }
}

/// The case.resolved.toml body (after its header line) a run at spacing h would write: a level is
/// reused only when its resolved case is exactly this (same case, overrides and spacing).
std::string resolved_body(const ConvergeOptions& o, double h)
{
  std::vector<std::string> sets = o.sets;
  sets.push_back(fmt::format("discretisation.spacing={:.17g}", h));
  const Scene s = load_scene(o.case_file, sets);
  std::ostringstream os;
  os << s.resolved << "\n";
  return os.str();
}

std::vector<double> resolve_times(const ConvergeOptions& o, const Scene& scene, const Tolerances& tol)
{
  if (!o.times.empty()) return o.times;
  // The case's [compare] times when the run reaches all of them, else T/3, 2T/3, T (as compare).
  const double T = scene.time.end;
  bool all = !tol.compare_times.empty();
  for (double t : tol.compare_times) all = all && t <= T * (1 + 1e-9);
  if (all) return tol.compare_times;
  return {T / 3.0, 2.0 * T / 3.0, T};
}

/// The error metrics tabulated against the reference: the whole-run ones (no '@') and the
/// centreline distance at each time.
bool tabulated(const std::string& key)
{
  if (key.rfind("centreline.", 0) == 0) return true;
  if (key.rfind("tip_history.", 0) == 0) return key.find('@') == std::string::npos;
  if (key.rfind("taylor.", 0) == 0) return true;
  if (key.rfind("field.", 0) == 0) return key.find('@') == std::string::npos;
  return false;
}

/// Scalar results of one run (Richardson candidates): tip x-displacement at the times, the
/// largest tip displacement, Taylor-bar metrics for wall cases.
nlohmann::json run_scalars(const RunRecord& r, const std::vector<double>& times)
{
  nlohmann::json s;
  const HistoryTable h = read_history(fmt::format("{}/{}/history.csv", r.dir, r.solver));
  for (double t : times) s["tip_x_m@" + time_key(t)] = tip_displacement_at(h, t)[0];
  double umax = 0.0;
  for (double t : h.column("time_s")) umax = std::max(umax, tip_displacement_at(h, t).norm());
  s["tip_max_m"] = umax;
  const RunCase rc = read_run_case(r.dir);
  if (rc.wall) {
    const Series ser = read_pvd(fmt::format("{}/{}/frames/{}.pvd", r.dir, r.solver, r.solver));
    const TaylorBarMetrics m =
        taylor_bar_metrics(ser.read(ser.size() - 1), ser.read(0), rc.wall_point, rc.wall_normal, rc.spacing);
    s["final_length_m"] = m.final_length;
    s["impact_radius_m"] = m.impact_radius;
    s["contact_radius_m"] = m.contact_radius;
    s["lift_m"] = m.lift;
    if (m.max_plastic_strain) s["max_plastic_strain"] = *m.max_plastic_strain;
  }
  return s;
}

std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.10e}", v) : std::string("nan"); }

/// The case text of a run directory: case.resolved.toml after its first (comment) line.
std::optional<std::string> resolved_case_text(const std::string& dir)
{
  std::ifstream is(dir + "/case.resolved.toml");
  if (!is) return std::nullopt;
  std::string header;
  std::getline(is, header);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

/// "commit (compiler, build type, flags)" of a build, for the messages.
std::string describe(const io::BuildInfo& b)
{
  if (b.commit.empty()) return "an unrecorded build";
  return fmt::format("{} ({}, {}, {})", b.commit, b.compiler, b.build_type, b.flags);
}

}  // namespace

ReuseDecision reuse_decision(const std::string& dir, const std::string& solver, double h, const std::string& case_text,
                             const io::BuildInfo& build)
{
  ReuseDecision d;
  const nlohmann::json summary = io::read_json_or_empty(dir + "/summary.json");
  if (!summary.contains(solver)) {
    d.reason = "no run";
    return d;
  }
  const nlohmann::json& e = summary[solver];
  if (const std::string st = e.value("status", ""); st != "completed") {
    d.reason = fmt::format("its status is '{}', not 'completed'", st);
    return d;
  }
  if (const double hs = e.value("spacing_m", -1.0); !(std::abs(hs - h) <= 1e-9 * h)) {
    d.reason = fmt::format("its spacing is {:.6g} m, this level's {:.6g} m", hs, h);
    return d;
  }
  if (!fs::exists(fmt::format("{}/{}/frames/{}.pvd", dir, solver, solver))) {
    d.reason = "its frames are missing";
    return d;
  }
  const std::optional<std::string> text = resolved_case_text(dir);
  if (!text) {
    d.reason = "its case.resolved.toml is missing";
    return d;
  }
  if (*text != case_text) {
    d.reason = "its case text (case.resolved.toml) differs from this study's";
    return d;
  }
  const io::BuildInfo made = io::BuildInfo::from_json(e.value("build", nlohmann::json::object()));
  if (made.id() != build.id()) {
    d.reason = fmt::format("it was built by {}, this build is {}", describe(made), describe(build));
    return d;
  }
  d.reuse = true;
  return d;
}

namespace {

/// What a study is run on: the validated options, the case, where it writes, its tolerances and
/// the times the runs are compared at.
struct Study {
  const ConvergeOptions& o;
  Scene scene;
  std::string out;
  Tolerances tol;
  std::string tol_file;
  std::vector<double> times;
  bool fem_ref = false;  ///< FE in the study: the finest FE run is every solver's reference
  int finest = 0;        ///< level index of the finest run

  double spacing(int level) const { return scene.spacing / std::pow(2.0, level); }
  bool has(const char* solver) const { return std::find(o.solvers.begin(), o.solvers.end(), solver) != o.solvers.end(); }
};

Study prepare_study(const ConvergeOptions& o)
{
  if (o.levels < 1) throw CompareError("converge: --levels must be at least 1");
  for (const auto& s : o.solvers)
    if (s != "sph" && s != "fem") throw CompareError(fmt::format("converge: unknown solver '{}'", s));
  Study st{o, Scene{}, "", Tolerances{}, o.tolerances, {}};
  try {
    st.scene = load_scene(o.case_file, o.sets);
  } catch (const CaseError& e) {
    throw CompareError(e.what());
  }
  st.out = o.out_dir.empty() ? "convergence/" + st.scene.name : o.out_dir;
  if (st.tol_file.empty()) {
    const fs::path cand = fs::path(o.case_file).parent_path() / "tolerances.toml";
    if (fs::exists(cand)) st.tol_file = cand.string();
  }
  if (!st.tol_file.empty()) st.tol = read_tolerances(st.tol_file);
  st.times = resolve_times(o, st.scene, st.tol);
  st.fem_ref = st.has("fem");
  st.finest = o.levels - 1;
  return st;
}

/// The memory preflight of `sphfem run` (cases/memory_estimate.h) at the finest level, before the
/// first level runs: a study whose finest level would not fit is refused (CaseError, exit 2) now,
/// not after the coarser levels have run.
void preflight_finest_level(const Study& st)
{
  std::vector<std::string> sets = st.o.sets;
  sets.push_back(fmt::format("discretisation.spacing={:.17g}", st.spacing(st.finest)));
  const Scene finest = load_scene(st.o.case_file, sets);
  for (const auto& s : st.o.solvers) preflight_memory(finest, s);
}

using Runs = std::map<std::pair<std::string, int>, RunRecord>;

/// Step 1: every (solver, level) run, reused when done at the same spacing, case text and build
/// (unless --force), else run through `sphfem run`.
Runs run_levels(const Study& st)
{
  const ConvergeOptions& o = st.o;
  Runs runs;
  // Pass 1: which runs are reused (in level order, as before); pass 2 runs the others, up to
  // --jobs at a time (issue 14 item 6). Two runs of one level share its directory and its
  // summary.json (a read-modify-write per run), so a level runs one solver at a time.
  std::vector<std::pair<std::string, int>> pending;
  for (int k = 0; k < o.levels; ++k) {
    const double h = st.spacing(k);
    const std::string dir = fmt::format("{}/level_{}", st.out, k);
    for (const auto& s : o.solvers) {
      RunRecord r;
      r.solver = s;
      r.level = k;
      r.spacing = h;
      r.dir = dir;
      const ReuseDecision reuse = reuse_decision(dir, s, h, resolved_body(o, h), io::build_info());
      if (!reuse.reuse && !o.force && reuse.reason != "no run" && !o.quiet)
        fmt::print("converge: level {} {}: not reusing {}: {}; rerunning\n", k, s, dir, reuse.reason);
      const bool done = reuse.reuse;
      if (done && !o.force) {
        r.reused = true;
        if (!o.quiet)
          fmt::print("converge: level {} (h = {:.4g} m) {}: reusing {} (commit {})\n", k, h, s, dir,
                     io::build_info().commit);
      } else {
        pending.emplace_back(s, k);
      }
      runs[{s, k}] = r;
    }
  }
  const int jobs = std::max(1, o.jobs);
  std::vector<Child> running;
  std::set<int> busy_levels;
  std::map<pid_t, std::pair<std::string, int>> key_of;
  std::string failure;
  auto finish_one = [&] {
    const Finished f = wait_any_run(running);
    const auto key = key_of.at(f.child.pid);
    busy_levels.erase(key.second);
    RunRecord& r = runs[key];
    r.process_s = f.seconds;
    if (!f.error.empty() && failure.empty()) failure = f.error;
    if (!o.quiet && f.error.empty())
      fmt::print("converge: level {} {}: finished in {:.2f} s\n", r.level, r.solver, f.seconds);
    std::fflush(stdout);
  };
  while ((!pending.empty() && failure.empty()) || !running.empty()) {
    // Start the first pending run whose level is free, while a job slot is.
    auto next = std::find_if(pending.begin(), pending.end(), [&](const auto& p) { return !busy_levels.count(p.second); });
    if (failure.empty() && static_cast<int>(running.size()) < jobs && next != pending.end()) {
      RunRecord& r = runs[*next];
      if (!o.quiet)
        fmt::print("converge: level {} (h = {:.4g} m) {}: running{} ...\n", r.level, r.spacing, r.solver,
                   o.ranks > 0 ? fmt::format(" on {} ranks", o.ranks) : std::string());
      std::fflush(stdout);
      std::error_code ec;
      fs::remove_all(fmt::format("{}/{}", r.dir, r.solver), ec);
      Child c = start_run(o, r.solver, r.spacing, r.dir);
      key_of[c.pid] = *next;
      busy_levels.insert(r.level);
      running.push_back(std::move(c));
      pending.erase(next);
      continue;
    }
    finish_one();
  }
  if (!failure.empty()) throw std::runtime_error(failure);
  for (auto& [key, r] : runs) {
    r.summary = io::read_json_or_empty(r.dir + "/summary.json")[r.solver];
    if (!o.quiet)
      fmt::print("converge: level {} {}: {} nodes, {:.2f} s\n", r.level, r.solver, r.summary.value("n_nodes", 0),
                 r.summary.value("wall_s", 0.0));
  }
  return runs;
}

/// Step 2: convergence.json's description of the study and of its reference.
nlohmann::json study_header(const Study& st)
{
  const ConvergeOptions& o = st.o;
  nlohmann::json j;
  j["schema"] = "sphfem-convergence/1";
  j["case"] = st.scene.name;
  j["case_file"] = o.case_file;
  j["sets"] = o.sets;
  j["levels"] = o.levels;
  j["solvers"] = o.solvers;
  j["times_s"] = st.times;
  j["reference"] = st.fem_ref ? nlohmann::json{{"kind", "finest_fem"}, {"solver", "fem"}, {"level", st.finest}}
                              : nlohmann::json{{"kind", "finest_same_solver"}, {"level", st.finest}};
  j["reference"]["note"] =
      st.fem_ref ? "errors against the FE run at the finest level (no analytic solution for this case)"
                 : "self-convergence: errors against the finest run of the same solver (no FE run in the study)";
  j["order_fit"] = "least squares of log(error) on log(spacing) over the finest three levels with a non-zero error";
  return j;
}

/// The tables the study accumulates, in the order the rows are made.
struct Tables {
  std::string errors = "solver,level,spacing_m,n_nodes,wall_s,metric,error\n";
  std::string scalars = "solver,level,spacing_m,metric,value\n";
  std::string orders_csv = "solver,metric,order,levels_used\n";
  nlohmann::json levels = nlohmann::json::array();
  nlohmann::json orders, richardson, flat = nlohmann::json::object();
};

/// Values per metric: spacing and value of every level that has one.
using MetricSeries = std::map<std::string, std::vector<double>>;

/// convergence.json's entry of one run (without its scalars and errors).
nlohmann::json level_entry(const RunRecord& r)
{
  const nlohmann::json build = r.summary.value("build", nlohmann::json::object());
  return {{"solver", r.solver},
          {"level", r.level},
          {"spacing_m", r.spacing},
          {"dir", r.dir},
          {"n_nodes", r.summary.value("n_nodes", 0)},
          {"min_edge_m", r.summary.value("min_edge_m", 0.0)},
          {"dt_s", r.summary.value("dt_s", 0.0)},
          {"wall_s", r.summary.value("wall_s", 0.0)},
          {"process_s", r.process_s},
          {"reused", r.reused},
          {"machine", r.summary.value("machine", "")},
          {"commit", build.value("commit", "not recorded")},
          {"build", build.value("id", "not recorded")},
          {"threads", r.summary.value("threads", 0)}};
}

/// The tabulated error metrics of run `r` against the reference run `ref` (compare_runs, nothing
/// written); adds them to the series and the error table.
nlohmann::json level_errors(const Study& st, const RunRecord& r, const RunRecord& ref, MetricSeries& err_h,
                            MetricSeries& err_v, nlohmann::json& lv, Tables& t)
{
  CompareOptions co;
  co.run_dir = r.dir;
  co.solver = r.solver;
  co.reference = ref.solver;
  co.reference_dir = ref.dir;
  co.times = st.times;
  co.interpolate = (r.level != st.finest);
  co.require_reference = true;
  co.write = false;
  co.tolerances = st.tol_file;
  const nlohmann::json m = compare_runs(co);
  nlohmann::json le;
  for (auto& [key, v] : m["scalars"].items())
    if (tabulated(key) && v.is_number()) {
      le[key] = v;
      err_h[key].push_back(r.spacing);
      err_v[key].push_back(v.get<double>());
      t.errors += fmt::format("{},{},{},{},{},{},{}\n", r.solver, r.level, num(r.spacing), lv["n_nodes"].get<long>(),
                              num(lv["wall_s"].get<double>()), key, num(v.get<double>()));
    }
  return le;
}

/// Observed order of every error metric of `label` (a solver, or "sph_vs_fem") and its error at the
/// finest level that has one.
void fit_orders(const std::string& label, const MetricSeries& err_h, const MetricSeries& err_v, Tables& t)
{
  for (const auto& [key, hs] : err_h) {
    const std::vector<double>& ev = err_v.at(key);
    const OrderFit f = fit_order(hs, ev);
    t.orders[label][key] = {{"order", f.valid ? nlohmann::json(f.order) : nlohmann::json(nullptr)},
                            {"levels_used", f.levels_used}};
    if (f.valid) t.flat[fmt::format("order.{}.{}", label, key)] = f.order;
    t.orders_csv += fmt::format("{},{},{},{}\n", label, key, f.valid ? num(f.order) : "nan", f.levels_used);
    double finest_err = std::numeric_limits<double>::quiet_NaN(), hmin = 1e300;
    for (std::size_t i = 0; i < hs.size(); ++i)
      if (hs[i] < hmin) {
        hmin = hs[i];
        finest_err = ev[i];
      }
    t.flat[fmt::format("finest.{}.{}", label, key)] = finest_err;
  }
}

/// Richardson extrapolation of every scalar of solver `s` over its finest three levels.
void extrapolate_scalars(const std::string& s, const MetricSeries& sc_h, const MetricSeries& sc_v, Tables& t)
{
  for (const auto& [key, hs] : sc_h) {
    const Richardson r = richardson(hs, sc_v.at(key));
    t.richardson[s][key] = {{"finest", r.finest},
                            {"extrapolated", r.valid ? nlohmann::json(r.extrapolated) : nlohmann::json(nullptr)},
                            {"order", r.valid ? nlohmann::json(r.order) : nlohmann::json(nullptr)},
                            {"valid", r.valid},
                            {"note", r.note}};
    if (r.valid) {
      t.richardson[s][key]["finest_error_estimate"] = std::abs(r.finest - r.extrapolated);
      t.scalars += fmt::format("{},richardson,0,{},{}\n", s, key, num(r.extrapolated));
    }
  }
}

/// Step 3, per solver: every level's entry, scalars and errors against the reference, then the
/// observed orders and the Richardson values.
void tabulate_solver(const Study& st, const Runs& runs, const std::string& s, Tables& t)
{
  const std::string ref_solver = st.fem_ref ? "fem" : s;
  const RunRecord& ref = runs.at({ref_solver, st.finest});
  MetricSeries err_h, err_v, sc_h, sc_v;
  for (int k = 0; k < st.o.levels; ++k) {
    const RunRecord& r = runs.at({s, k});
    nlohmann::json lv = level_entry(r);
    const nlohmann::json scal = run_scalars(r, st.times);
    lv["scalars"] = scal;
    for (auto& [key, v] : scal.items()) {
      sc_h[key].push_back(r.spacing);
      sc_v[key].push_back(v.get<double>());
      t.scalars += fmt::format("{},{},{},{},{}\n", s, k, num(r.spacing), key, num(v.get<double>()));
    }
    if (!(s == ref_solver && k == st.finest)) lv["errors"] = level_errors(st, r, ref, err_h, err_v, lv, t);
    t.levels.push_back(lv);
  }
  fit_orders(s, err_h, err_v, t);
  extrapolate_scalars(s, sc_h, sc_v, t);
}

/// Step 4 (both solvers in the study): SPH against FE on the same node set at every level; writes
/// level_k/metrics.json and level_k/compare/.
void tabulate_sph_vs_fem(const Study& st, const Runs& runs, Tables& t)
{
  MetricSeries hh, vv;
  for (int k = 0; k < st.o.levels; ++k) {
    const RunRecord& r = runs.at({"sph", k});
    CompareOptions co;
    co.run_dir = r.dir;
    co.solver = "sph";
    co.reference = "fem";
    co.times = st.times;
    co.require_reference = true;
    co.tolerances = st.tol_file;
    const nlohmann::json m = compare_runs(co);
    for (auto& [key, v] : m["scalars"].items())
      if (tabulated(key) && v.is_number()) {
        hh[key].push_back(r.spacing);
        vv[key].push_back(v.get<double>());
        t.errors += fmt::format("sph_vs_fem,{},{},{},{},{},{}\n", k, num(r.spacing), r.summary.value("n_nodes", 0),
                                num(r.summary.value("wall_s", 0.0)), key, num(v.get<double>()));
      }
  }
  // The finest error of sph_vs_fem is its last level's (every level has the same metrics).
  for (const auto& [key, hs] : hh) {
    const OrderFit f = fit_order(hs, vv[key]);
    t.orders["sph_vs_fem"][key] = {{"order", f.valid ? nlohmann::json(f.order) : nlohmann::json(nullptr)},
                                   {"levels_used", f.levels_used}};
    if (f.valid) t.flat[fmt::format("order.sph_vs_fem.{}", key)] = f.order;
    t.orders_csv += fmt::format("sph_vs_fem,{},{},{}\n", key, f.valid ? num(f.order) : "nan", f.levels_used);
    t.flat[fmt::format("finest.sph_vs_fem.{}", key)] = vv[key].back();
  }
}

/// Step 5: the checks of the tolerances, convergence.json and the three tables.
nlohmann::json write_study(const Study& st, nlohmann::json j, const Tables& t)
{
  j["runs"] = t.levels;
  j["orders"] = t.orders;
  j["richardson"] = t.richardson;
  j["scalars"] = t.flat;
  j["tolerances_file"] = st.tol_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(st.tol_file);
  j["checks"] = evaluate(st.tol, t.flat, "convergence", st.spacing(st.finest));
  j["tables"] = {{"errors", "convergence_errors.csv"},
                 {"orders", "convergence_orders.csv"},
                 {"scalars", "convergence_scalars.csv"}};
  io::write_text_atomic(st.out + "/convergence_errors.csv", t.errors);
  io::write_text_atomic(st.out + "/convergence_orders.csv", t.orders_csv);
  io::write_text_atomic(st.out + "/convergence_scalars.csv", t.scalars);
  io::write_json_atomic(st.out + "/convergence.json", j);
  return j;
}

}  // namespace

nlohmann::json run_convergence(const ConvergeOptions& o)
{
  const Study st = prepare_study(o);
  preflight_finest_level(st);
  io::make_directories(st.out);
  const Runs runs = run_levels(st);
  nlohmann::json j = study_header(st);
  Tables t;
  for (const auto& s : o.solvers) tabulate_solver(st, runs, s, t);
  if (st.fem_ref && st.has("sph")) tabulate_sph_vs_fem(st, runs, t);
  return write_study(st, std::move(j), t);
}

}  // namespace sphfem::compare
