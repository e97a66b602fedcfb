#include "compare/compare_runs.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "compare/case_metrics.h"
#include "compare/centreline.h"
#include "compare/field_difference.h"
#include "compare/mesh_interpolator.h"
#include "compare/node_matching.h"
#include "compare/tolerances.h"
#include "io/atomic_file.h"

namespace sphfem::compare {

namespace fs = std::filesystem;

namespace {

struct SolverOutput {
  std::string solver, dir;
  std::string label;  ///< column / key prefix: the solver name, "<name>_ref" for a same-solver reference
  Series series;
  HistoryTable history;
  nlohmann::json summary;
};

bool has_output(const std::string& dir, const std::string& solver)
{
  return fs::exists(fmt::format("{}/{}/frames/{}.pvd", dir, solver, solver));
}

SolverOutput open_output(const std::string& dir, const std::string& solver)
{
  SolverOutput o;
  o.solver = solver;
  o.dir = dir;
  o.series = read_pvd(fmt::format("{}/{}/frames/{}.pvd", dir, solver, solver));
  o.history = read_history(fmt::format("{}/{}/history.csv", dir, solver));
  const nlohmann::json s = io::read_json_or_empty(dir + "/summary.json");
  o.summary = s.contains(solver) ? s[solver] : nlohmann::json::object();
  return o;
}

nlohmann::json provenance(const SolverOutput& o)
{
  nlohmann::json p = {{"run_dir", o.dir}};
  for (const char* k : {"machine", "spacing_m", "min_edge_m", "n_nodes", "n_steps", "dt_s", "wall_s", "threads",
                        "status", "end_time_s", "frames"})
    if (o.summary.contains(k)) p[k] = o.summary[k];
  return p;
}

std::string fmt_num(double v) { return std::isfinite(v) ? fmt::format("{:.10e}", v) : std::string("nan"); }

double rel_diff(double a, double b) { return b != 0.0 ? (a - b) / std::abs(b) : std::numeric_limits<double>::quiet_NaN(); }

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::vector<double> default_times(double t_end) { return {t_end / 3.0, 2.0 * t_end / 3.0, t_end}; }

}  // namespace

std::string time_key(double t) { return fmt::format("{:.6g}", t); }

namespace {
std::string& shipped_cases_dir()
{
#ifdef SPHFEM_SOURCE_DIR
  static std::string dir = std::string(SPHFEM_SOURCE_DIR) + "/cases";
#else
  static std::string dir;
#endif
  return dir;
}
}  // namespace

std::string resolved_from(const std::string& run_dir)
{
  std::ifstream is(run_dir + "/case.resolved.toml");
  std::string first;
  const std::string tag = "# Resolved from ";
  if (!(is && std::getline(is, first)) || first.rfind(tag, 0) != 0) return "";
  std::string file = first.substr(tag.size());
  const auto colon = file.rfind(':');
  if (colon != std::string::npos) file = file.substr(0, colon);
  return file;
}

std::string find_tolerances(const std::string& run_dir)
{
  if (const std::string file = resolved_from(run_dir); !file.empty()) {
    const fs::path cand = fs::path(file).parent_path() / "tolerances.toml";
    if (fs::exists(cand)) return cand.string();
  }
  if (!shipped_cases_dir().empty()) try {
      const RunCase rc = read_run_case(run_dir);
      const fs::path cand = fs::path(shipped_cases_dir()) / rc.name / "tolerances.toml";
      if (fs::exists(cand)) return cand.string();
    } catch (const CompareError&) {
    }
  return "";
}

void set_shipped_cases_dir(const std::string& dir) { shipped_cases_dir() = dir; }

namespace {

/// Step 1: the run case, the compared output A, the reference output B (when there is one) and the
/// tolerances.
struct Inputs {
  std::string ref_dir, out_dir;
  RunCase rc;
  SolverOutput A;
  std::optional<SolverOutput> B;
  Tolerances tol;
  std::string tol_file;
};

Inputs open_inputs(const CompareOptions& opt)
{
  Inputs in;
  in.ref_dir = opt.reference_dir.empty() ? opt.run_dir : opt.reference_dir;
  in.out_dir = opt.out_dir.empty() ? opt.run_dir : opt.out_dir;
  in.rc = read_run_case(opt.run_dir);
  if (!has_output(opt.run_dir, opt.solver))
    throw CompareError(fmt::format("{}/{}/frames/{}.pvd: no such file (no {} output in '{}')", opt.run_dir, opt.solver,
                                   opt.solver, opt.solver, opt.run_dir));
  in.A = open_output(opt.run_dir, opt.solver);
  in.A.label = opt.solver;
  if (has_output(in.ref_dir, opt.reference)) {
    in.B = open_output(in.ref_dir, opt.reference);
    in.B->label = opt.reference == opt.solver ? opt.reference + "_ref" : opt.reference;
  } else if (opt.require_reference)
    throw CompareError(fmt::format("{}/{}/frames/{}.pvd: no such file (no {} output to compare with)", in.ref_dir,
                                   opt.reference, opt.reference, opt.reference));
  in.tol_file = opt.tolerances.empty() ? find_tolerances(opt.run_dir) : opt.tolerances;
  if (!in.tol_file.empty()) in.tol = read_tolerances(in.tol_file);
  return in;
}

/// Step 2: the reference configurations (t = 0 frames), how B's nodes map onto A's (matched by
/// node_id on one node set, interpolated across two), volumes and axial layers.
struct ReferenceGeometry {
  Frame a0;
  std::optional<Frame> b0;
  NodeMatch match;
  std::optional<MeshInterpolator> interp;
  std::vector<MeshInterpolator::Location> locs;
  NodalVolumes vol_a;
  AxialLayers layers_a;
  std::optional<NodalVolumes> vol_b;
  std::optional<AxialLayers> layers_b;
  double length = 0.0;
};

ReferenceGeometry reference_geometry(const CompareOptions& opt, const Inputs& in)
{
  ReferenceGeometry g;
  g.a0 = in.A.series.read(0);
  if (in.B) {
    g.b0 = in.B->series.read(0);
    if (!opt.interpolate) {
      g.match = match_nodes(g.a0, *g.b0);
    } else {
      g.interp.emplace(*g.b0);
      g.locs.reserve(g.a0.size());
      for (const auto& X : g.a0.points) g.locs.push_back(g.interp->locate(X));
    }
  }
  g.vol_a = lumped_volumes(g.a0);
  g.layers_a = axial_layers(g.a0, opt.axis);
  if (in.B && opt.interpolate) {
    g.vol_b = lumped_volumes(*g.b0);
    g.layers_b = axial_layers(*g.b0, opt.axis);
  }
  g.length = g.layers_b ? g.layers_b->length() : g.layers_a.length();
  return g;
}

/// The last time both outputs reach.
double common_end_time(const Inputs& in)
{
  double t_end = in.A.series.times.back();
  if (in.B) t_end = std::min(t_end, in.B->series.times.back());
  return t_end;
}

/// Step 3: the requested times, else the case's [compare] times, else T/3, 2T/3, T.
std::vector<double> comparison_times(const CompareOptions& opt, const Inputs& in, double t_end)
{
  std::vector<double> times = opt.times;
  if (times.empty()) {
    for (double t : in.tol.compare_times)
      if (t <= t_end * (1 + 1e-9)) times.push_back(t);
    if (times.size() != in.tol.compare_times.size() || times.empty()) times = default_times(t_end);
  }
  return times;
}

/// Step 4: what metrics.json says about the comparison itself.
nlohmann::json metrics_header(const CompareOptions& opt, const Inputs& in, const ReferenceGeometry& g)
{
  const auto& B = in.B;
  nlohmann::json m;
  m["schema"] = "sphfem-metrics/1";
  m["case"] = in.rc.name;
  m["run_dir"] = opt.run_dir;
  m["solver"] = opt.solver;
  m["reference"] = B ? nlohmann::json(opt.reference) : nlohmann::json(nullptr);
  m["labels"] = {{"solver", in.A.label}, {"reference", B ? nlohmann::json(B->label) : nlohmann::json(nullptr)}};
  m["reference_dir"] = in.ref_dir;
  m["comparison"] = B ? (opt.interpolate ? "interpolated (different node sets)" : "same node set, matched by node_id")
                      : fmt::format("not run: no {} output in '{}'", opt.reference, in.ref_dir);
  m["provenance"][opt.solver] = provenance(in.A);
  if (B) m["provenance"][B->label] = provenance(*B);
  m["length_m"] = g.length;
  m["axis"] = std::string(1, "xyz"[opt.axis]);
  m["nodes"] = g.a0.size();
  m["volumes"] = g.vol_a.source;
  if (B && !opt.interpolate)
    m["node_matching"] = {{"nodes", g.a0.size()},
                          {"max_initial_position_difference_m", g.match.max_position_difference},
                          {"tolerance_m", g.match.tolerance}};
  m["tolerances_file"] = in.tol_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(in.tol_file);
  return m;
}

/// The outputs present: A, then B when there is one.
std::vector<const SolverOutput*> outputs(const Inputs& in)
{
  std::vector<const SolverOutput*> o{&in.A};
  if (in.B) o.push_back(&*in.B);
  return o;
}

/// Step 5: conservation figures from the solvers' summaries.
void conservation(const Inputs& in, nlohmann::json& m, nlohmann::json& scalars)
{
  for (const SolverOutput* o : outputs(in)) {
    nlohmann::json c;
    for (const char* k : {"energy_error_rel", "momentum_drift_rel", "angular_momentum_drift_rel", "wall_s", "n_nodes"})
      if (o->summary.contains(k) && o->summary[k].is_number()) {
        c[k] = o->summary[k];
        scalars[fmt::format("{}.{}", o->label, k)] = o->summary[k];
      }
    m["conservation"][o->label] = c;
  }
}

/// The reference nodes on the plane z = const closest to the centre of the z extent.
std::vector<std::size_t> midplane_nodes(const Frame& a0)
{
  std::vector<std::size_t> midplane;
  double zlo = 1e300, zhi = -1e300;
  for (const auto& X : a0.points) {
    zlo = std::min(zlo, X[2]);
    zhi = std::max(zhi, X[2]);
  }
  const double zc = 0.5 * (zlo + zhi);
  double znear = zlo;
  for (const auto& X : a0.points)
    if (std::abs(X[2] - zc) < std::abs(znear - zc)) znear = X[2];
  const double ztol = 1e-6 * std::max(zhi - zlo, 1e-300) + 1e-300;
  for (std::size_t i = 0; i < a0.size(); ++i)
    if (std::abs(a0.points[i][2] - znear) <= ztol) midplane.push_back(i);
  return midplane;
}

/// What the per-time comparisons accumulate: the CSV tables, their JSON, the maxima over time.
struct TimeTables {
  std::string sa, sb;  ///< column prefixes of A and B
  std::string cl_csv, fe_csv, mp_csv;
  nlohmann::json cl_json = nlohmann::json::array(), fe_json = nlohmann::json::array();
  double cl_max = 0.0, cl_rms = 0.0;
  std::map<std::string, double> field_l2_max, field_linf_max;
  std::vector<std::size_t> midplane;
  std::vector<std::string> mp_fields;
  bool mp_header = false;
  nlohmann::json times_used = nlohmann::json::array();
};

TimeTables start_tables(const Inputs& in, const CompareOptions& opt, const Frame& a0)
{
  TimeTables t;
  t.sa = in.A.label;
  t.sb = in.B ? in.B->label : opt.reference;
  t.cl_csv = "time_s,layer,s_m," + fmt::format("{0}_x_m,{0}_y_m,{0}_z_m", t.sa);
  if (in.B) t.cl_csv += fmt::format(",{0}_x_m,{0}_y_m,{0}_z_m,distance_m", t.sb);
  t.cl_csv += "\n";
  t.fe_csv =
      "time_s,field,components,l2_abs,l2_ref,l2_rel,linf_abs,linf_ref,linf_rel,linf_node_id,linf_X_m,linf_Y_m,"
      "linf_Z_m\n";
  t.midplane = midplane_nodes(a0);
  return t;
}

/// B's frame at A's output time t; the outputs must share output times.
Frame reference_frame_at(const SolverOutput& B, double t)
{
  Frame fb = B.series.read(B.series.nearest(t));
  if (std::abs(fb.time - t) > 1e-6 * std::max(1e-300, std::abs(t)) + 1e-12)
    throw CompareError(fmt::format("'{}' has no frame at t = {:.9g} s (closest: {:.9g} s in '{}'): the outputs "
                                   "must share output times (same output.interval)",
                                   B.series.pvd, t, fb.time, fb.file));
  return fb;
}

/// Centrelines of both frames at time t, their distance (scalars, JSON) and the centreline rows.
void compare_centrelines(const CompareOptions& opt, const ReferenceGeometry& g, const Frame& fa,
                         const std::optional<Frame>& fb, double t, TimeTables& tt, nlohmann::json& scalars)
{
  const Centreline ca = centreline(g.layers_a, g.vol_a.volume, fa);
  std::optional<Centreline> cb;
  std::optional<CentrelineDifference> cd;
  if (fb) {
    cb = opt.interpolate ? centreline(*g.layers_b, g.vol_b->volume, *fb)
                         : centreline(g.layers_a, g.vol_a.volume, *fb, &g.match.other_index);
    cd = centreline_difference(ca, *cb, g.length);
    tt.cl_max = std::max(tt.cl_max, cd->max_rel());
    tt.cl_rms = std::max(tt.cl_rms, cd->rms_rel());
    const std::string k = time_key(t);
    scalars["centreline.max_rel@" + k] = cd->max_rel();
    scalars["centreline.rms_rel@" + k] = cd->rms_rel();
    tt.cl_json.push_back({{"time_s", t},
                          {"max_distance_m", cd->max_distance},
                          {"rms_distance_m", cd->rms_distance},
                          {"max_rel_length", cd->max_rel()},
                          {"rms_rel_length", cd->rms_rel()},
                          {"s_at_max_m", cd->s_at_max}});
  } else {
    tt.cl_json.push_back({{"time_s", t}});
  }
  for (std::size_t k = 0; k < ca.s.size(); ++k) {
    tt.cl_csv += fmt::format("{},{},{},{},{},{}", fmt_num(t), k, fmt_num(ca.s[k]), fmt_num(ca.point[k][0]),
                             fmt_num(ca.point[k][1]), fmt_num(ca.point[k][2]));
    if (cb) {
      const Eigen::Vector3d pb = cb->at(ca.s[k]);
      tt.cl_csv += fmt::format(",{},{},{},{}", fmt_num(pb[0]), fmt_num(pb[1]), fmt_num(pb[2]), fmt_num(cd->distance[k]));
    }
    tt.cl_csv += "\n";
  }
}

/// L2 / Linf differences of every compared point array at time t.
void compare_fields(const CompareOptions& opt, const ReferenceGeometry& g, const Frame& fa, const Frame& fb, double t,
                    TimeTables& tt, nlohmann::json& scalars)
{
  std::vector<std::string> names = opt.fields;
  if (names.empty())
    for (const auto& [name, arr] : fa.arrays)
      if (fb.has(name)) names.push_back(name);
  for (const auto& name : names) {
    FieldDifference d;
    if (!opt.interpolate) {
      d = field_difference(name, fa, fb, g.match.other_index, g.vol_a.volume, g.a0);
    } else {
      const PointArray ref = g.interp->interpolate(fb.array(name), g.locs);
      d = field_difference(name, t, fa.array(name), ref, g.vol_a.volume, fa.node_id, g.a0.points, fa.points);
    }
    tt.fe_json.push_back(d.to_json());
    tt.fe_csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", fmt_num(t), name, d.components,
                             fmt_num(d.l2_abs), fmt_num(d.l2_ref), fmt_num(d.l2_rel), fmt_num(d.linf_abs),
                             fmt_num(d.linf_ref), fmt_num(d.linf_rel), d.linf_node_id,
                             fmt_num(d.linf_reference_position[0]), fmt_num(d.linf_reference_position[1]),
                             fmt_num(d.linf_reference_position[2]));
    const std::string k = time_key(t);
    if (std::isfinite(d.l2_rel)) {
      scalars[fmt::format("field.{}.l2_rel@{}", name, k)] = d.l2_rel;
      tt.field_l2_max[name] = std::max(tt.field_l2_max[name], d.l2_rel);
    }
    if (std::isfinite(d.linf_rel)) {
      scalars[fmt::format("field.{}.linf_rel@{}", name, k)] = d.linf_rel;
      tt.field_linf_max[name] = std::max(tt.field_linf_max[name], d.linf_rel);
    }
  }
}

/// Mid-plane node values at time t (same node set only: the reference values of the same nodes).
void midplane_rows(const ReferenceGeometry& g, const Frame& fa, const std::optional<Frame>& fb, double t,
                   TimeTables& tt)
{
  if (!tt.mp_header) {
    for (const auto& [name, arr] : fa.arrays)
      if (arr.components == 1) tt.mp_fields.push_back(name);
    tt.mp_csv = fmt::format("time_s,node_id,X_m,Y_m,Z_m,{0}_x_m,{0}_y_m,{0}_z_m", tt.sa);
    if (fb) tt.mp_csv += fmt::format(",{0}_x_m,{0}_y_m,{0}_z_m", tt.sb);
    for (const auto& f : tt.mp_fields) {
      tt.mp_csv += fmt::format(",{}_{}", tt.sa, f);
      if (fb) tt.mp_csv += fmt::format(",{}_{}", tt.sb, f);
    }
    tt.mp_csv += "\n";
    tt.mp_header = true;
  }
  for (auto i : tt.midplane) {
    const auto& X = g.a0.points[i];
    tt.mp_csv += fmt::format("{},{},{},{},{},{},{},{}", fmt_num(t), fa.node_id[i], fmt_num(X[0]), fmt_num(X[1]),
                             fmt_num(X[2]), fmt_num(fa.points[i][0]), fmt_num(fa.points[i][1]),
                             fmt_num(fa.points[i][2]));
    const std::size_t j = fb ? g.match.other_index[i] : 0;
    if (fb)
      tt.mp_csv += fmt::format(",{},{},{}", fmt_num(fb->points[j][0]), fmt_num(fb->points[j][1]),
                               fmt_num(fb->points[j][2]));
    for (const auto& f : tt.mp_fields) {
      tt.mp_csv += "," + fmt_num(fa.array(f).values[i]);
      if (fb) tt.mp_csv += "," + (fb->has(f) ? fmt_num(fb->array(f).values[j]) : std::string("nan"));
    }
    tt.mp_csv += "\n";
  }
}

/// Step 6, at each requested time: A's nearest frame and B's at the same time, then centrelines,
/// field differences and mid-plane rows.
void compare_at_time(const CompareOptions& opt, const Inputs& in, const ReferenceGeometry& g, double t_req,
                     TimeTables& tt, nlohmann::json& scalars)
{
  const Frame fa = in.A.series.read(in.A.series.nearest(t_req));
  check_same_order(g.a0, fa);
  const double t = fa.time;
  tt.times_used.push_back(t);
  std::optional<Frame> fb;
  if (in.B) {
    fb = reference_frame_at(*in.B, t);
    check_same_order(*g.b0, *fb);
  }
  compare_centrelines(opt, g, fa, fb, t, tt, scalars);
  if (fb) compare_fields(opt, g, fa, *fb, t, tt, scalars);
  if (!opt.interpolate) midplane_rows(g, fa, fb, t, tt);
}

/// Step 7: the centreline and field summaries over the times.
void summarise_times(const Inputs& in, const TimeTables& tt, nlohmann::json& m, nlohmann::json& scalars)
{
  m["times_s"] = tt.times_used;
  m["centreline"] = {{"definition",
                      "volume-weighted centroid of each cross-section layer of nodes grouped by reference axial "
                      "coordinate; distance |c_a(s) - c_ref(s)|, max over layers and trapezoidal RMS over s, relative "
                      "to the length L"},
                     {"times", tt.cl_json},
                     {"csv", "compare/centrelines.csv"}};
  if (in.B) {
    m["centreline"]["max_rel_length"] = tt.cl_max;
    m["centreline"]["rms_rel_length"] = tt.cl_rms;
    scalars["centreline.max_rel"] = tt.cl_max;
    scalars["centreline.rms_rel"] = tt.cl_rms;
    m["fields"] = tt.fe_json;
    for (const auto& [name, v] : tt.field_l2_max) scalars[fmt::format("field.{}.l2_rel", name)] = v;
    for (const auto& [name, v] : tt.field_linf_max) scalars[fmt::format("field.{}.linf_rel", name)] = v;
  }
}

/// Step 8: the tip displacement history of both (its distance) or of A alone; returns its CSV.
std::string compare_tip_history(const Inputs& in, const TimeTables& tt, nlohmann::json& m, nlohmann::json& scalars)
{
  const auto& A = in.A;
  const auto& B = in.B;
  std::string tip_csv = fmt::format("time_s,{0}_tip_x_m,{0}_tip_y_m,{0}_tip_z_m", tt.sa);
  if (B) {
    const TipHistoryDifference th = tip_history_difference(A.history, B->history);
    m["tip_history"] = th.to_json();
    scalars["tip_history.max_rel"] = th.max_rel();
    scalars["tip_history.rms_rel"] = th.rms_rel();
    tip_csv += fmt::format(",{0}_tip_x_m,{0}_tip_y_m,{0}_tip_z_m,distance_m\n", tt.sb);
    for (std::size_t k = 0; k < th.time.size(); ++k)
      tip_csv += fmt::format("{},{},{},{},{},{},{},{}\n", fmt_num(th.time[k]), fmt_num(th.a[k][0]),
                             fmt_num(th.a[k][1]), fmt_num(th.a[k][2]), fmt_num(th.ref[k][0]), fmt_num(th.ref[k][1]),
                             fmt_num(th.ref[k][2]), fmt_num(th.distance[k]));
  } else {
    tip_csv += "\n";
    const auto t = A.history.column("time_s");
    for (std::size_t k = 0; k < t.size(); ++k) {
      const Eigen::Vector3d u = tip_displacement_at(A.history, t[k]);
      tip_csv += fmt::format("{},{},{},{}\n", fmt_num(t[k]), fmt_num(u[0]), fmt_num(u[1]), fmt_num(u[2]));
    }
  }
  for (const auto& tj : tt.times_used) {
    const double t = tj.get<double>();
    const Eigen::Vector3d u = tip_displacement_at(A.history, t);
    scalars[fmt::format("{}.tip_x@{}", tt.sa, time_key(t))] = u[0];
    if (B) scalars[fmt::format("{}.tip_x@{}", tt.sb, time_key(t))] = tip_displacement_at(B->history, t)[0];
  }
  return tip_csv;
}

/// The Taylor-bar geometry scalars of one solver's metrics under `label`.
void taylor_scalars(const std::string& label, const TaylorBarMetrics& tm, nlohmann::json& scalars)
{
  scalars[label + ".final_length_m"] = tm.final_length;
  scalars[label + ".impact_radius_m"] = tm.impact_radius;
  scalars[label + ".contact_radius_m"] = tm.contact_radius;
  scalars[label + ".lift_m"] = tm.lift;
}

/// Step 9 (wall cases): Taylor-bar geometry metrics at the last common frame, from the frames of
/// both solvers, their relative differences, and the values the solvers put in their summaries.
void compare_taylor_bar(const Inputs& in, const ReferenceGeometry& g, const TimeTables& tt, double t_end,
                        nlohmann::json& m, nlohmann::json& scalars)
{
  const auto& rc = in.rc;
  const Frame la = in.A.series.read(in.A.series.nearest(t_end));
  const TaylorBarMetrics ta = taylor_bar_metrics(la, g.a0, rc.wall_point, rc.wall_normal, rc.spacing);
  m["taylor_bar"][tt.sa] = ta.to_json();
  taylor_scalars(tt.sa, ta, scalars);
  if (ta.max_plastic_strain) scalars[tt.sa + ".max_plastic_strain"] = *ta.max_plastic_strain;
  if (in.B) {
    const Frame lb = in.B->series.read(in.B->series.nearest(la.time));
    const TaylorBarMetrics tb = taylor_bar_metrics(lb, *g.b0, rc.wall_point, rc.wall_normal, rc.spacing);
    m["taylor_bar"][tt.sb] = tb.to_json();
    taylor_scalars(tt.sb, tb, scalars);
    nlohmann::json d = {{"final_length_rel_diff", num(rel_diff(ta.final_length, tb.final_length))},
                        {"impact_radius_rel_diff", num(rel_diff(ta.impact_radius, tb.impact_radius))}};
    scalars["taylor.final_length_rel_diff"] = std::abs(rel_diff(ta.final_length, tb.final_length));
    scalars["taylor.impact_radius_rel_diff"] = std::abs(rel_diff(ta.impact_radius, tb.impact_radius));
    if (tb.max_plastic_strain) scalars[tt.sb + ".max_plastic_strain"] = *tb.max_plastic_strain;
    if (ta.max_plastic_strain && tb.max_plastic_strain) {
      const double r = rel_diff(*ta.max_plastic_strain, *tb.max_plastic_strain);
      d["max_plastic_strain_rel_diff"] = num(r);
      if (std::isfinite(r)) scalars["taylor.max_plastic_strain_rel_diff"] = std::abs(r);
    }
    m["taylor_bar"]["differences"] = d;
  }
  for (const SolverOutput* o : outputs(in))
    for (const char* k :
         {"final_length_m", "impact_radius_m", "contact_radius_m", "lift_m", "max_equivalent_plastic_strain"})
      if (o->summary.contains(k)) m["taylor_bar"][o->label]["summary_" + std::string(k)] = o->summary[k];
}

/// Step 10: the CSV tables under out_dir/compare/ and metrics.json.
void write_outputs(const Inputs& in, const TimeTables& tt, const std::string& tip_csv, nlohmann::json& m)
{
  const std::string& out_dir = in.out_dir;
  io::make_directories(out_dir + "/compare");
  io::write_text_atomic(out_dir + "/compare/centrelines.csv", tt.cl_csv);
  io::write_text_atomic(out_dir + "/compare/tip_history.csv", tip_csv);
  if (in.B) io::write_text_atomic(out_dir + "/compare/field_errors.csv", tt.fe_csv);
  if (!tt.mp_csv.empty()) io::write_text_atomic(out_dir + "/compare/midplane.csv", tt.mp_csv);
  m["tables"] = {{"centrelines", "compare/centrelines.csv"}, {"tip_history", "compare/tip_history.csv"}};
  if (in.B) m["tables"]["field_errors"] = "compare/field_errors.csv";
  if (!tt.mp_csv.empty()) m["tables"]["midplane"] = "compare/midplane.csv";
  io::write_json_atomic(out_dir + "/metrics.json", m);
}

}  // namespace

nlohmann::json compare_runs(const CompareOptions& opt)
{
  const Inputs in = open_inputs(opt);
  const ReferenceGeometry g = reference_geometry(opt, in);
  const double t_end = common_end_time(in);
  const std::vector<double> times = comparison_times(opt, in, t_end);
  nlohmann::json m = metrics_header(opt, in, g);
  nlohmann::json scalars = nlohmann::json::object();
  conservation(in, m, scalars);
  TimeTables tt = start_tables(in, opt, g.a0);
  for (double t : times) compare_at_time(opt, in, g, t, tt, scalars);
  summarise_times(in, tt, m, scalars);
  const std::string tip_csv = compare_tip_history(in, tt, m, scalars);
  if (in.rc.wall) compare_taylor_bar(in, g, tt, t_end, m, scalars);
  m["scalars"] = scalars;
  m["checks"] = evaluate(in.tol, scalars, "compare", in.rc.spacing);
  if (opt.write) write_outputs(in, tt, tip_csv, m);
  return m;
}

}  // namespace sphfem::compare
