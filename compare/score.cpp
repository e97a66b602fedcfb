#include "compare/score.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <optional>

#include <fmt/format.h>
#include <toml++/toml.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPointSet.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkPoints.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include "compare/case_metrics.h"
#include "compare/centreline.h"
#include "compare/compare_runs.h"
#include "compare/field_difference.h"
#include "compare/history_table.h"
#include "compare/mesh_interpolator.h"
#include "compare/node_matching.h"
#include "compare/tolerances.h"
#include "io/atomic_file.h"

namespace sphfem::compare {

namespace fs = std::filesystem;

namespace {

bool ends_with(const std::string& s, const std::string& e)
{
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

const char* kIdNames[] = {"node_id", "id", "particle_id", "ids"};

/// One .vtu/.vtp file: points, ids and point arrays. `time` < 0: read the TimeValue field.
Frame read_vtk_points(const std::string& path, double time, const std::string& id_array)
{
  if (!fs::exists(path)) throw ScoreInputError(fmt::format("{}: no such file", path));
  if (ends_with(path, ".pvtu")) {  // a partitioned sphfem frame (io/vtu_series.h): its pieces merged
    if (time < 0) throw ScoreInputError(fmt::format("{}: a .pvtu frame is read through its .pvd (the times)", path));
    Frame f;
    try {
      f = read_vtu(path, time);
    } catch (const CompareError& e) {
      throw ScoreInputError(e.what());
    }
    f.cells.clear();  // what a .vtu gives here: points, ids and point arrays (particles, no mesh)
    f.nodes_per_cell = 0;
    return f;
  }
  vtkPointSet* ps = nullptr;
  vtkNew<vtkXMLUnstructuredGridReader> ug;
  vtkNew<vtkXMLPolyDataReader> pd;
  if (ends_with(path, ".vtu")) {
    ug->SetFileName(path.c_str());
    ug->Update();
    ps = ug->GetOutput();
  } else if (ends_with(path, ".vtp")) {
    pd->SetFileName(path.c_str());
    pd->Update();
    ps = pd->GetOutput();
  } else {
    throw ScoreInputError(fmt::format("{}: expected a .vtu or .vtp file", path));
  }
  if (!ps || ps->GetNumberOfPoints() == 0) throw ScoreInputError(fmt::format("{}: no points (not a VTK XML file?)", path));
  Frame f;
  f.file = path;
  if (time < 0) {
    vtkDataArray* tv = ps->GetFieldData() ? ps->GetFieldData()->GetArray("TimeValue") : nullptr;
    if (!tv)
      throw ScoreInputError(fmt::format("{}: no TimeValue field (expected a .pvd collection naming the times, or a "
                                        "TimeValue field array in each file)",
                                        path));
    time = tv->GetComponent(0, 0);
  }
  f.time = time;
  vtkPointData* data = ps->GetPointData();
  std::string idname;
  if (!id_array.empty()) {
    if (data->GetArray(id_array.c_str())) idname = id_array;
  } else {
    for (const char* c : kIdNames)
      if (data->GetArray(c)) {
        idname = c;
        break;
      }
  }
  if (idname.empty()) {
    std::string have;
    for (int a = 0; a < data->GetNumberOfArrays(); ++a)
      have += std::string(have.empty() ? "" : ", ") + (data->GetArrayName(a) ? data->GetArrayName(a) : "?");
    throw ScoreInputError(fmt::format("{}: no particle id array (expected {}; the file has: {})", path,
                                      id_array.empty() ? "node_id, id, particle_id or ids" : id_array, have));
  }
  read_point_set(ps, idname, f);
  return f;
}

/// CSV: time_s,id,x_m,y_m,z_m and scalar columns; one row per particle per time.
std::vector<Frame> read_csv_series(const std::string& path)
{
  HistoryTable t;
  try {
    t = read_history(path);
  } catch (const CompareError& e) {
    throw ScoreInputError(e.what());
  }
  for (const char* c : {"time_s", "id", "x_m", "y_m", "z_m"})
    if (!t.has(c))
      throw ScoreInputError(fmt::format("{}: no column '{}' (expected the header time_s,id,x_m,y_m,z_m[,scalar "
                                        "fields], docs/outputs.md)",
                                        path, c));
  auto col = [&](const std::string& c) { return std::size_t(std::find(t.columns.begin(), t.columns.end(), c) - t.columns.begin()); };
  const std::size_t ct = col("time_s"), ci = col("id"), cx = col("x_m"), cy = col("y_m"), cz = col("z_m");
  std::map<double, Frame> by_time;
  for (const auto& r : t.rows) {
    Frame& f = by_time[r[ct]];
    f.file = path;
    f.time = r[ct];
    f.points.emplace_back(r[cx], r[cy], r[cz]);
    f.node_id.push_back(static_cast<std::int64_t>(std::llround(r[ci])));
    for (std::size_t c = 0; c < t.columns.size(); ++c)
      if (c != ct && c != ci && c != cx && c != cy && c != cz) f.arrays[t.columns[c]].values.push_back(r[c]);
  }
  std::vector<Frame> out;
  for (auto& [time, f] : by_time) out.push_back(std::move(f));
  return out;
}

/// Puts a frame's points in ascending id order; throws on repeated ids.
void sort_by_id(Frame& f)
{
  std::vector<std::size_t> order(f.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return f.node_id[a] < f.node_id[b]; });
  Frame g = f;
  for (std::size_t k = 0; k < order.size(); ++k) {
    g.points[k] = f.points[order[k]];
    g.node_id[k] = f.node_id[order[k]];
    if (k > 0 && g.node_id[k] == g.node_id[k - 1])
      throw ScoreInputError(fmt::format("{} (t = {:.9g} s): particle id {} appears twice (ids must be unique)", f.file,
                                        f.time, g.node_id[k]));
  }
  for (auto& [name, arr] : g.arrays) {
    const auto& src = f.arrays.at(name).values;
    for (std::size_t k = 0; k < order.size(); ++k)
      for (int c = 0; c < arr.components; ++c) arr.values[k * arr.components + c] = src[order[k] * arr.components + c];
  }
  f = std::move(g);
}

void check_finite(const Frame& f)
{
  for (std::size_t i = 0; i < f.size(); ++i)
    if (!f.points[i].allFinite())
      throw ScoreInputError(fmt::format("{} (t = {:.9g} s): particle id {} has a non-finite position (NaN or inf): "
                                        "expected finite coordinates in metres",
                                        f.file, f.time, f.node_id[i]));
  for (const auto& [name, arr] : f.arrays)
    for (std::size_t k = 0; k < arr.values.size(); ++k)
      if (!std::isfinite(arr.values[k]))
        throw ScoreInputError(fmt::format("{} (t = {:.9g} s): point array '{}' of particle id {} is not finite", f.file,
                                          f.time, name, f.node_id[k / arr.components]));
}

std::string list_times(const ParticleSeries& s)
{
  std::string out;
  for (std::size_t k = 0; k < s.frames.size() && k < 12; ++k) out += fmt::format("{}{:.6g}", k ? ", " : "", s.frames[k].time);
  if (s.frames.size() > 12) out += fmt::format(", ... ({} frames, last {:.6g})", s.frames.size(), s.frames.back().time);
  return out;
}

double extent(const std::vector<Eigen::Vector3d>& X, int d)
{
  double lo = 1e300, hi = -1e300;
  for (const auto& x : X) {
    lo = std::min(lo, x[d]);
    hi = std::max(hi, x[d]);
  }
  return hi - lo;
}

/// The cloud is the case's body: its longest reference extent along the case's axis and of the
/// body's size (units: metres); `expected` is the body's extent along `axis`.
void check_geometry(const Frame& f0, int axis, double expected, const std::string& what)
{
  const double e = extent(f0.points, axis);
  int longest = 0;
  for (int d = 1; d < 3; ++d)
    if (extent(f0.points, d) > extent(f0.points, longest)) longest = d;
  const double r = e / expected;
  if (r > 300 && r < 3000)
    throw ScoreInputError(fmt::format("{}: the t = 0 frame spans {:.6g} along {} where the {} is {:.6g} m: the "
                                      "positions look like millimetres; expected metres",
                                      f0.file, e, "xyz"[axis], what, expected));
  if (r < 1.0 / 300 && r > 1.0 / 3000)
    throw ScoreInputError(fmt::format("{}: the t = 0 frame spans {:.6g} along {} where the {} is {:.6g} m: the "
                                      "positions look like kilometres; expected metres",
                                      f0.file, e, "xyz"[axis], what, expected));
  if (longest != axis && extent(f0.points, longest) > 1.5 * e)
    throw ScoreInputError(fmt::format("{}: the body's longest extent at t = 0 is along {}, the case's {} is along {} "
                                      "(expected the case's orientation: docs/outputs.md)",
                                      f0.file, "xyz"[longest], what, "xyz"[axis]));
  if (r < 0.7 || r > 1.05)
    throw ScoreInputError(fmt::format("{}: the t = 0 frame spans {:.6g} m along {}, the case's {} {:.6g} m (expected "
                                      "the shipped case's geometry at t = 0, within a particle spacing)",
                                      f0.file, e, "xyz"[axis], what, expected));
}

/// Cross-section layers of a particle cloud: bins of width d along `axis` centred on X_min + k d.
AxialLayers cloud_layers(const Frame& f0, int axis, double d)
{
  double lo = 1e300;
  for (const auto& X : f0.points) lo = std::min(lo, X[axis]);
  std::map<long, std::vector<std::size_t>> bins;
  for (std::size_t i = 0; i < f0.size(); ++i) bins[std::lround((f0.points[i][axis] - lo) / d)].push_back(i);
  AxialLayers L;
  L.axis = axis;
  for (auto& [k, members] : bins) {
    double s = 0.0;
    for (auto i : members) s += f0.points[i][axis];
    L.s.push_back(s / members.size());
    L.members.push_back(std::move(members));
  }
  return L;
}

/// Linear extrapolation of a centreline from its last two layers to s.
Eigen::Vector3d extrapolate_end(const Centreline& c, double s)
{
  const std::size_t n = c.s.size();
  if (n < 2) return c.point.back();
  const double w = (s - c.s[n - 1]) / (c.s[n - 1] - c.s[n - 2]);
  return c.point[n - 1] + w * (c.point[n - 1] - c.point[n - 2]);
}

/// The cloud's centreline with its ends at the body's end faces s0 and s1 (the layer centres of
/// particle centres stop half a spacing short), by linear extrapolation of the end layers.
Centreline with_ends(Centreline c, double s0, double s1)
{
  if (c.s.size() < 2) return c;
  const double w0 = (s0 - c.s[0]) / (c.s[1] - c.s[0]);
  const Eigen::Vector3d p0 = c.point[0] + w0 * (c.point[1] - c.point[0]);
  const Eigen::Vector3d p1 = extrapolate_end(c, s1);
  if (s0 < c.s.front() - 1e-12) {
    c.s.insert(c.s.begin(), s0);
    c.point.insert(c.point.begin(), p0);
  }
  if (s1 > c.s.back() + 1e-12) {
    c.s.push_back(s1);
    c.point.push_back(p1);
  }
  return c;
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string fmt_num(double v) { return std::isfinite(v) ? fmt::format("{:.10e}", v) : std::string("nan"); }

/// Martin & Moyce (1952) points (T, Z/a) of the case's data file.
std::vector<std::pair<double, double>> martin_moyce(const std::string& file)
{
  std::ifstream is(file);
  if (!is) throw CompareError(fmt::format("{}: no such file (the dam-break experiment data)", file));
  std::vector<std::pair<double, double>> pts;
  std::string line;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("series", 0) == 0) continue;
    double a, T, Z;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf", &a, &T, &Z) == 3) pts.emplace_back(T, Z);
  }
  return pts;
}

double interp(const std::vector<double>& x, const std::vector<double>& y, double q)
{
  if (q <= x.front()) return y.front();
  for (std::size_t k = 1; k < x.size(); ++k)
    if (q <= x[k]) return y[k - 1] + (y[k] - y[k - 1]) * (q - x[k - 1]) / (x[k] - x[k - 1]);
  return y.back();
}

/// RMS of Z(T) against the experiment over the points with Z/a < 4 and T within the run.
std::pair<double, int> surge_rms(const std::vector<double>& T, const std::vector<double>& Z,
                                 const std::vector<std::pair<double, double>>& exp)
{
  double s = 0.0;
  int n = 0;
  for (const auto& [Te, Ze] : exp)
    if (Ze < 4.0 && Te <= T.back()) {
      const double d = interp(T, Z, Te) - Ze;
      s += d * d;
      ++n;
    }
  return {n ? std::sqrt(s / n) : std::nan(""), n};
}

nlohmann::json score_dam_break(const ParticleSeries& s, const ScoreOptions& o, const toml::table& t, nlohmann::json j)
{
  auto vec = [&](const char* sec, const char* key) {
    std::array<double, 3> v{};
    if (const toml::array* a = t[sec][key].as_array())
      for (std::size_t d = 0; d < 3 && d < a->size(); ++d) v[d] = (*a)[d].value_or(0.0);
    return v;
  };
  const auto origin = vec("fluid", "block_origin"), size = vec("fluid", "block_size"), g = vec("body", "gravity");
  const double a = size[0], x0 = origin[0], gn = std::hypot(g[0], g[1], g[2]);
  // Times: frames up to the case's end time, none further apart than the case's own frame
  // interval (output.vtu_interval): the front is interpolated linearly between frames, and a gap
  // wider than our own frames' would be scored with a larger interpolation error than ours.
  const double T_end = t["time"]["end"].value_or(0.0), dt_frames = t["output"]["vtu_interval"].value_or(0.0);
  const double ttol = 1e-4 * T_end;
  if (s.frames.back().time < T_end - ttol)
    throw ScoreInputError(fmt::format("{}: the last frame is at t = {:.6g} s: expected frames up to the case's end "
                                      "time {:.6g} s (frames at: {})",
                                      s.source, s.frames.back().time, T_end, list_times(s)));
  for (std::size_t k = 1; k < s.frames.size(); ++k)
    if (dt_frames > 0 && s.frames[k].time - s.frames[k - 1].time > dt_frames + ttol)
      throw ScoreInputError(fmt::format("{}: no frame between t = {:.6g} s and {:.6g} s: expected frames at least "
                                        "every {:.6g} s (the case's output.vtu_interval; frames at: {})",
                                        s.source, s.frames[k - 1].time, s.frames[k].time, dt_frames, list_times(s)));
  // Fluid particles only: a `kind` point array (0 fluid, else wall: sphfem's own output) excludes
  // wall particles; without it every particle is fluid. Frames are in id order, so one index list.
  std::vector<std::size_t> fluid;
  const Frame& all0 = s.frames.front();
  for (std::size_t i = 0; i < all0.size(); ++i)
    if (!all0.has("kind") || all0.array("kind").values[i] == 0.0) fluid.push_back(i);
  Frame f0;
  f0.file = all0.file;
  for (auto i : fluid) f0.points.push_back(all0.points[i]);
  check_geometry(f0, 1, size[1], "water column height");
  double xmax0 = -1e300;
  for (const auto& x : f0.points) xmax0 = std::max(xmax0, x[0]);
  const double delta = x0 + a - xmax0;  // half-spacing offset of the front particles at t = 0
  const double tscale = std::sqrt(2.0 * gn / a);
  std::vector<double> T, Zraw, Z;
  std::string csv = "time_s,T,Z_over_a_raw,Z_over_a\n";
  for (const auto& f : s.frames) {
    double xm = -1e300;
    for (auto i : fluid) xm = std::max(xm, f.points[i][0]);
    T.push_back(f.time * tscale);
    Zraw.push_back((xm - x0) / a);
    Z.push_back((xm + delta - x0) / a);
    csv += fmt::format("{},{},{},{}\n", fmt_num(f.time), fmt_num(T.back()), fmt_num(Zraw.back()), fmt_num(Z.back()));
  }
  const std::string data = fs::path(resolved_from(o.reference_dir)).parent_path().string() + "/martin_moyce_1952.csv";
  const auto exp = martin_moyce(data);
  const auto [rms, n] = surge_rms(T, Z, exp);
  const auto [rms_raw, n_raw] = surge_rms(T, Zraw, exp);
  j["surge_front"] = {{"experiment", data},
                      {"rms_Z_over_a", num(rms)},
                      {"rms_Z_over_a_raw", num(rms_raw)},
                      {"points", n},
                      {"front_offset_m", delta},
                      {"note", "front = max_i x_i + delta, delta = (x0 + a) - max_i X_i at t = 0 (the front particles' "
                               "half spacing); RMS over the Martin & Moyce points with Z/a < 4"}};
  j["scalars"]["surge_front.rms_Z_over_a"] = num(rms);
  // Ours (the reference run's SPH history), by the same definition (our particles are also centres).
  const std::string ours = o.reference_dir + "/sph/history.csv";
  if (fs::exists(ours)) {
    const HistoryTable h = read_history(ours);
    if (h.has("surge_front_m")) {
      std::vector<double> To, Zo;
      const auto tt = h.column("time_s"), xf = h.column("surge_front_m");
      for (std::size_t k = 0; k < tt.size(); ++k) {
        To.push_back(tt[k] * tscale);
        Zo.push_back((xf[k] - x0) / a);
      }
      j["surge_front"]["ours_rms_Z_over_a_raw"] = num(surge_rms(To, Zo, exp).first);
    }
  }
  j["tables"]["surge_front"] = csv;
  return j;
}

}  // namespace

std::size_t ParticleSeries::nearest(double t) const
{
  std::size_t best = 0;
  for (std::size_t i = 1; i < frames.size(); ++i)
    if (std::abs(frames[i].time - t) < std::abs(frames[best].time - t)) best = i;
  return best;
}

ParticleSeries read_particle_series(const std::vector<std::string>& files, const std::string& id_array)
{
  if (files.empty()) throw ScoreInputError("no result files given (expected a .pvd, a .csv or .vtu/.vtp files)");
  ParticleSeries s;
  s.source = files.front();
  if (files.size() == 1 && ends_with(files[0], ".csv")) {
    s.frames = read_csv_series(files[0]);
  } else if (files.size() == 1 && ends_with(files[0], ".pvd")) {
    Series pvd;
    try {
      pvd = read_pvd(files[0]);
    } catch (const CompareError& e) {
      throw ScoreInputError(e.what());
    }
    for (std::size_t k = 0; k < pvd.size(); ++k) s.frames.push_back(read_vtk_points(pvd.files[k], pvd.times[k], id_array));
  } else {
    for (const auto& f : files) {
      if (ends_with(f, ".pvd") || ends_with(f, ".csv"))
        throw ScoreInputError(fmt::format("{}: a .pvd or .csv result set is given alone (got {} files)", f, files.size()));
      s.frames.push_back(read_vtk_points(f, -1.0, id_array));
    }
  }
  std::sort(s.frames.begin(), s.frames.end(), [](const Frame& a, const Frame& b) { return a.time < b.time; });
  for (auto& f : s.frames) {
    sort_by_id(f);
    check_finite(f);
  }
  const Frame& f0 = s.frames.front();
  const double tl = s.frames.back().time;
  if (std::abs(f0.time) > 1e-9 * std::max(tl, 1e-300))
    throw ScoreInputError(fmt::format("{}: the first frame is at t = {:.9g} s: expected a frame at t = 0 (the reference "
                                      "positions, by which layers and fields are traced)",
                                      s.source, f0.time));
  for (const auto& f : s.frames)
    if (f.node_id != f0.node_id)
      throw ScoreInputError(fmt::format("{} (t = {:.9g} s): the particle ids differ from those at t = 0 ({} against {} "
                                        "particles): expected ids that persist over time",
                                        f.file, f.time, f.size(), f0.size()));
  return s;
}

nlohmann::json score_series(const ParticleSeries& s, const ScoreOptions& o)
{
  const RunCase rc = read_run_case(o.reference_dir);
  const toml::table t = parse_toml_file(rc.file, "the reference run's resolved case");
  const Frame& e0 = s.frames.front();
  nlohmann::json j;
  j["schema"] = "sphfem-score/1";
  j["case"] = rc.name;
  j["label"] = o.label;
  j["source"] = s.source;
  j["reference_dir"] = o.reference_dir;
  j["particles"] = e0.size();
  j["frames"] = s.frames.size();
  j["scalars"] = nlohmann::json::object();
  if (t["case"]["physics"].value_or(std::string("solid")) == "fluid") {
    if (t["analysis"]["kind"].value_or(std::string()) != "dam_break" && rc.name.rfind("dam_break_2d", 0) != 0)
      throw ScoreInputError(fmt::format("{}: case '{}': sphfem score scores oscillating_cylinder, taylor_bar and "
                                        "dam_break_2d",
                                        rc.file, rc.name));
    return score_dam_break(s, o, t, j);
  }

  // Solids: the FE reference of the run directory.
  const std::string& rs = o.reference_solver;
  const std::string pvd = o.reference_dir + "/" + rs + "/frames/" + rs + ".pvd";
  if (!fs::exists(pvd))
    throw CompareError(fmt::format("{}: no such file (the reference run needs the FE solver: sphfem run CASE --solver "
                                   "fem --out {})",
                                   pvd, o.reference_dir));
  const Series fe = read_pvd(pvd);
  const Frame fe0 = fe.read(0);
  const int axis = o.axis;
  const double body_length = rc.length > 0 ? rc.length : extent(fe0.points, axis);
  check_geometry(e0, axis, body_length, "body length");
  const double pi = std::acos(-1.0);
  const double d = std::cbrt(pi * rc.radius * rc.radius * body_length / static_cast<double>(e0.size()));
  j["spacing_estimate_m"] = d;
  j["reference_solver"] = rs;
  j["reference_nodes"] = fe0.size();

  // Times: the case's compare times (else T/3, 2T/3, T); a frame of the cloud within 1e-4 T of each.
  const double T = rc.end_time;
  const double ttol = 1e-4 * T;
  if (s.frames.back().time < T - ttol)
    throw ScoreInputError(fmt::format("{}: the last frame is at t = {:.6g} s: expected frames up to the case's end "
                                      "time {:.6g} s (frames at: {})",
                                      s.source, s.frames.back().time, T, list_times(s)));
  std::vector<double> times = o.times;
  if (times.empty()) {
    const std::string tf = find_tolerances(o.reference_dir);
    if (!tf.empty()) times = read_tolerances(tf).compare_times;
    if (times.empty())  // as compare does: the reference's frames nearest to T/3, 2T/3, T
      for (double tq : {T / 3, 2 * T / 3, T}) times.push_back(fe.times[fe.nearest(tq)]);
  }
  for (double tq : times)
    if (std::abs(s.frames[s.nearest(tq)].time - tq) > ttol)
      throw ScoreInputError(fmt::format("{}: no frame at t = {:.6g} s (within {:.2g} s): expected frames at the case's "
                                        "compare times {}; the result set has frames at {}",
                                        s.source, tq, ttol, fmt::join(times, ", "), list_times(s)));

  const NodalVolumes vol_e = lumped_volumes(e0);
  const AxialLayers layers_e = cloud_layers(e0, axis, d);
  const AxialLayers layers_f = axial_layers(fe0, axis);
  const NodalVolumes vol_f = lumped_volumes(fe0);
  const double length = layers_f.length();
  const double s_top = layers_f.s.back();
  const MeshInterpolator interp(fe0);
  std::vector<MeshInterpolator::Location> locs;
  for (const auto& X : e0.points) locs.push_back(interp.locate(X));
  j["layers"] = layers_e.s.size();
  const double s_bottom = layers_f.s.front();
  double e0_offset = 0.0;  // (a) above: the cloud's t = 0 centreline against the FE's
  {
    const Centreline c0 = with_ends(centreline(layers_e, vol_e.volume, e0), s_bottom, s_top);
    const Centreline f0 = centreline(layers_f, vol_f.volume, fe0);
    e0_offset = centreline_difference(c0, f0, length).max_distance;
  }
  j["centreline_offset_at_t0_m"] = e0_offset;

  // Centrelines, positions and fields at the compare times.
  std::string cl_csv = fmt::format("time_s,layer,s_m,{0}_x_m,{0}_y_m,{0}_z_m,{1}_x_m,{1}_y_m,{1}_z_m,distance_m\n", o.label, rs);
  nlohmann::json cl = nlohmann::json::array(), fields = nlohmann::json::array();
  double cl_max = 0, cl_rms = 0;
  for (double tq : times) {
    const Frame& fe_t = s.frames[s.nearest(tq)];
    const std::size_t ib = fe.nearest(fe_t.time);
    const Frame fb = fe.read(ib);
    if (std::abs(fb.time - fe_t.time) > ttol)
      throw CompareError(fmt::format("{}: no FE frame at t = {:.6g} s (closest {:.6g} s)", pvd, fe_t.time, fb.time));
    const Centreline ca = with_ends(centreline(layers_e, vol_e.volume, fe_t), s_bottom, s_top);
    const Centreline cb = centreline(layers_f, vol_f.volume, fb);
    const CentrelineDifference cd = centreline_difference(ca, cb, length);
    // Resolution floor: what a cloud sampling exactly the reference deformation would still score.
    // (a) its layers' centroids at t = 0 are off the axis by up to e0 (a lattice cut by a circle,
    // jitter), which a cross-section's rotation carries along; (b) linear interpolation between
    // layers of spacing h misses at most h^2/8 max|c''|, and the linear extrapolation of the end
    // layers over h/2 at most (1/2)(h/2)(3h/2) max|c''| = 3h^2/8 max|c''|: together h^2/2 max|c''|,
    // h the larger of the cloud's and the FE's layer spacing.
    double curv = 0.0;
    for (std::size_t k = 1; k + 1 < cb.s.size(); ++k) {
      const double h1 = cb.s[k] - cb.s[k - 1], h2 = cb.s[k + 1] - cb.s[k];
      curv = std::max(curv, (2.0 * ((cb.point[k + 1] - cb.point[k]) / h2 - (cb.point[k] - cb.point[k - 1]) / h1) / (h1 + h2)).norm());
    }
    const double hf = layers_f.s.size() > 1 ? length / (layers_f.s.size() - 1) : 0.0;
    cl_max = std::max(cl_max, cd.max_rel());
    cl_rms = std::max(cl_rms, cd.rms_rel());
    const std::string k = time_key(fe_t.time);
    j["scalars"]["centreline.max_rel@" + k] = cd.max_rel();
    j["scalars"]["centreline.rms_rel@" + k] = cd.rms_rel();
    cl.push_back({{"time_s", fe_t.time},
                  {"max_distance_m", cd.max_distance},
                  {"rms_distance_m", cd.rms_distance},
                  {"max_rel_length", cd.max_rel()},
                  {"rms_rel_length", cd.rms_rel()},
                  {"s_at_max_m", cd.s_at_max},
                  {"max_curvature_1_m", curv},
                  {"interpolation_floor_m", e0_offset + 0.5 * std::pow(std::max(hf, d), 2) * curv}});
    for (std::size_t l = 0; l < ca.s.size(); ++l) {
      const Eigen::Vector3d pb = cb.at(ca.s[l]);
      cl_csv += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", fmt_num(fe_t.time), l, fmt_num(ca.s[l]),
                            fmt_num(ca.point[l][0]), fmt_num(ca.point[l][1]), fmt_num(ca.point[l][2]), fmt_num(pb[0]),
                            fmt_num(pb[1]), fmt_num(pb[2]), fmt_num(cd.distance[l]));
    }
    // Deformed shape: displacement x - X of the cloud against the FE's at the same material points.
    PointArray ua{3, {}}, ub{3, {}};
    const auto xb = interp.positions(fb, locs);
    for (std::size_t i = 0; i < e0.size(); ++i)
      for (int c = 0; c < 3; ++c) {
        ua.values.push_back(fe_t.points[i][c] - e0.points[i][c]);
        ub.values.push_back(xb[i][c] - e0.points[i][c]);
      }
    std::vector<std::pair<std::string, std::pair<PointArray, PointArray>>> diffs{{"displacement", {ua, ub}}};
    for (const auto& [name, arr] : fe_t.arrays)
      if (name != "displacement" && fb.has(name) && fb.array(name).components == arr.components)
        diffs.push_back({name, {arr, interp.interpolate(fb.array(name), locs)}});
    for (const auto& [name, ab] : diffs) {
      const FieldDifference fd =
          field_difference(name, fe_t.time, ab.first, ab.second, vol_e.volume, e0.node_id, e0.points, fe_t.points);
      fields.push_back(fd.to_json());
      if (std::isfinite(fd.l2_rel)) j["scalars"][fmt::format("field.{}.l2_rel@{}", name, k)] = fd.l2_rel;
      if (std::isfinite(fd.linf_rel)) j["scalars"][fmt::format("field.{}.linf_rel@{}", name, k)] = fd.linf_rel;
    }
  }
  j["times_s"] = times;
  j["centreline"] = {{"definition",
                      "particles binned by reference axial coordinate into layers of the cloud's spacing; each "
                      "layer's centroid at the members' mean s against the FE centreline interpolated there"},
                     {"times", cl},
                     {"length_m", length},
                     {"max_rel_length", cl_max},
                     {"rms_rel_length", cl_rms}};
  j["scalars"]["centreline.max_rel"] = cl_max;
  j["scalars"]["centreline.rms_rel"] = cl_rms;
  j["fields"] = fields;
  j["tables"]["centrelines"] = cl_csv;

  // Tip history: the cloud's centreline extrapolated to the top face, as a history table.
  HistoryTable th;
  th.file = s.source;
  th.columns = {"time_s", "tip_displacement_x_m", "tip_displacement_y_m", "tip_displacement_z_m"};
  const Eigen::Vector3d tip0 = extrapolate_end(centreline(layers_e, vol_e.volume, e0), s_top);
  std::string tip_csv = fmt::format("time_s,{0}_tip_x_m,{0}_tip_y_m,{0}_tip_z_m\n", o.label);
  for (const auto& f : s.frames) {
    const Eigen::Vector3d u = extrapolate_end(centreline(layers_e, vol_e.volume, f), s_top) - tip0;
    th.rows.push_back({f.time, u[0], u[1], u[2]});
    tip_csv += fmt::format("{},{},{},{}\n", fmt_num(f.time), fmt_num(u[0]), fmt_num(u[1]), fmt_num(u[2]));
  }
  const HistoryTable fh = read_history(o.reference_dir + "/" + rs + "/history.csv");
  if (!rc.wall) {
    const TipHistoryDifference tdiff = tip_history_difference(th, fh);
    j["tip_history"] = tdiff.to_json();
    j["tip_history"]["definition"] = "cloud centreline extrapolated linearly from its last two layers to the top face";
    j["scalars"]["tip_history.max_rel"] = tdiff.max_rel();
    j["scalars"]["tip_history.rms_rel"] = tdiff.rms_rel();
  }
  j["tables"]["tip_history"] = tip_csv;

  // Taylor bar: final length, impact radius, max plastic strain, with the half-spacing correction.
  if (rc.wall) {
    const Eigen::Vector3d n = rc.wall_normal.normalized();
    const Frame& fl = s.frames.back();
    double face0 = 1e300, top0 = -1e300;
    for (const auto& X : e0.points) {
      face0 = std::min(face0, (X - rc.wall_point).dot(n));
      top0 = std::max(top0, (X - rc.wall_point).dot(n));
    }
    // The impact-face layer: particles within half a spacing of the lowest reference layer.
    std::vector<std::size_t> face;
    for (std::size_t i = 0; i < e0.size(); ++i)
      if ((e0.points[i] - rc.wall_point).dot(n) - face0 <= 0.5 * d) face.push_back(i);
    auto radius_of = [&](const Frame& f) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (auto i : face) c += f.points[i];
      c /= static_cast<double>(face.size());
      double r = 0.0;
      for (auto i : face) {
        const Eigen::Vector3d v = f.points[i] - c;
        r = std::max(r, (v - v.dot(n) * n).norm());
      }
      return r;
    };
    double hi = -1e300, lo = 1e300;
    for (const auto& x : fl.points) {
      hi = std::max(hi, x.dot(n));
      lo = std::min(lo, x.dot(n));
    }
    // The FE body's surface at t = 0 against the cloud's outermost centres.
    double fe_lo = 1e300, fe_hi = -1e300;
    for (const auto& X : fe0.points) {
      fe_lo = std::min(fe_lo, (X - rc.wall_point).dot(n));
      fe_hi = std::max(fe_hi, (X - rc.wall_point).dot(n));
    }
    const double d_face = face0 - fe_lo, d_top = fe_hi - top0, d_rad = rc.radius - radius_of(e0);
    const double r0 = radius_of(e0), r = radius_of(fl);
    const double lambda_a = r > 0 ? (r0 / r) * (r0 / r) : 1.0;
    const double L_raw = hi - lo, R_raw = r;
    const double L = L_raw + d_top + d_face * lambda_a;
    const double R = r0 > 0 ? R_raw * (r0 + d_rad) / r0 : R_raw;
    nlohmann::json tb = {{"time_s", fl.time},
                         {"final_length_m", L},
                         {"impact_radius_m", R},
                         {"final_length_raw_m", L_raw},
                         {"impact_radius_raw_m", R_raw},
                         {"offsets_at_t0_m", {{"face", d_face}, {"top", d_top}, {"radial", d_rad}}},
                         {"face_axial_stretch", lambda_a},
                         {"correction_uncertainty_m", {{"final_length", d_face * std::abs(1 - lambda_a)},
                                                       {"impact_radius", std::abs(R - R_raw - d_rad)}}},
                         {"face_particles", face.size()}};
    if (fl.has("equivalent_plastic_strain")) {
      const auto& e = fl.array("equivalent_plastic_strain").values;
      tb["max_equivalent_plastic_strain"] = *std::max_element(e.begin(), e.end());
      j["scalars"][o.label + ".max_plastic_strain"] = tb["max_equivalent_plastic_strain"];
    } else {
      tb["max_equivalent_plastic_strain"] = nullptr;
    }
    // The FE's own metrics, as compare computes them, for the differences.
    const Frame lb = fe.read(fe.nearest(fl.time));
    const TaylorBarMetrics tf = taylor_bar_metrics(lb, fe0, rc.wall_point, rc.wall_normal, rc.spacing);
    tb["fem"] = tf.to_json();
    tb["final_length_rel_diff"] = (L - tf.final_length) / tf.final_length;
    tb["impact_radius_rel_diff"] = (R - tf.impact_radius) / tf.impact_radius;
    j["taylor_bar"] = tb;
    j["scalars"][o.label + ".final_length_m"] = L;
    j["scalars"][o.label + ".impact_radius_m"] = R;
    j["scalars"]["taylor.final_length_rel_diff"] = std::abs(L - tf.final_length) / tf.final_length;
    j["scalars"]["taylor.impact_radius_rel_diff"] = std::abs(R - tf.impact_radius) / tf.impact_radius;
  }
  return j;
}

void write_score(const nlohmann::json& score, const std::string& dir)
{
  io::make_directories(dir);
  nlohmann::json j = score;
  nlohmann::json tables = nlohmann::json::object();
  if (j.contains("tables"))
    for (const auto& [name, text] : j["tables"].items()) {
      io::write_text_atomic(dir + "/" + name + ".csv", text.get<std::string>());
      tables[name] = name + ".csv";
    }
  j["tables"] = tables;
  io::write_json_atomic(dir + "/score.json", j);
}

}  // namespace sphfem::compare

#include <random>

#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkIdTypeArray.h>
#include <vtkSmartPointer.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridWriter.h>

namespace sphfem::compare {

ParticleSeries resample_run(const std::string& pvd, double h, double jitter, unsigned seed)
{
  const Series run = read_pvd(pvd);
  const Frame r0 = run.read(0);
  const MeshInterpolator interp(r0);
  Eigen::Vector3d lo = r0.points[0], hi = r0.points[0];
  for (const auto& X : r0.points) {
    lo = lo.cwiseMin(X);
    hi = hi.cwiseMax(X);
  }
  const int dim = r0.nodes_per_cell == 4 ? 2 : 3;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter * h, jitter * h);
  std::vector<Eigen::Vector3d> X;
  std::array<long, 3> n{1, 1, 1};
  for (int d = 0; d < dim; ++d) n[d] = std::max(1L, std::lround((hi[d] - lo[d]) / h));
  for (long k = 0; k < n[2]; ++k)
    for (long j = 0; j < n[1]; ++j)
      for (long i = 0; i < n[0]; ++i) {
        Eigen::Vector3d p = lo + h * Eigen::Vector3d(i + 0.5, j + 0.5, dim == 3 ? k + 0.5 : 0.0);
        for (int d = 0; d < dim; ++d) p[d] += u(rng);
        if (interp.locate(p).inside) X.push_back(p);
      }
  std::vector<MeshInterpolator::Location> locs;
  for (const auto& p : X) locs.push_back(interp.locate(p));
  ParticleSeries s;
  s.source = pvd + " (resampled)";
  for (std::size_t k = 0; k < run.size(); ++k) {
    const Frame f = run.read(k);
    Frame g;
    g.file = s.source;
    g.time = f.time;
    g.points = k == 0 ? X : interp.positions(f, locs);
    g.node_id.resize(X.size());
    std::iota(g.node_id.begin(), g.node_id.end(), std::int64_t{1});
    for (const auto& [name, arr] : f.arrays)
      if (arr.components == 1 && name != "volume") g.arrays[name] = interp.interpolate(arr, locs);
    s.frames.push_back(std::move(g));
  }
  return s;
}

ParticleSeries jitter_particles(const std::string& pvd, double h, double jitter, unsigned seed)
{
  ParticleSeries run = read_particle_series({pvd});
  const Frame& r0 = run.frames.front();
  std::vector<std::size_t> fluid;  // sphfem's `kind` array: 0 fluid, else wall
  for (std::size_t i = 0; i < r0.size(); ++i)
    if (!r0.has("kind") || r0.array("kind").values[i] == 0.0) fluid.push_back(i);
  const int dim = extent(r0.points, 2) > 0.0 ? 3 : 2;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter * h, jitter * h);
  std::vector<Eigen::Vector3d> offset(fluid.size(), Eigen::Vector3d::Zero());
  for (auto& e : offset)
    for (int d = 0; d < dim; ++d) e[d] = u(rng);
  ParticleSeries s;
  s.source = pvd + " (jittered)";
  for (const Frame& f : run.frames) {
    Frame g;
    g.file = s.source;
    g.time = f.time;
    for (std::size_t k = 0; k < fluid.size(); ++k) {
      g.points.push_back(f.points[fluid[k]] + offset[k]);
      g.node_id.push_back(f.node_id[fluid[k]]);
    }
    for (const auto& [name, arr] : f.arrays)
      if (arr.components == 1 && name != "kind") {
        PointArray& a = g.arrays[name];
        for (auto i : fluid) a.values.push_back(arr.values[i]);
      }
    s.frames.push_back(std::move(g));
  }
  return s;
}

std::string write_particle_series(const ParticleSeries& s, const std::string& dir, const std::string& format)
{
  io::make_directories(dir);
  if (format == "csv") {
    std::string header = "time_s,id,x_m,y_m,z_m";
    const auto& a0 = s.frames.front().arrays;
    for (const auto& [name, arr] : a0) header += "," + name;
    std::string text = header + "\n";
    for (const auto& f : s.frames)
      for (std::size_t i = 0; i < f.size(); ++i) {
        text += fmt::format("{},{},{},{},{}", fmt_num(f.time), f.node_id[i], fmt_num(f.points[i][0]),
                            fmt_num(f.points[i][1]), fmt_num(f.points[i][2]));
        for (const auto& [name, arr] : a0) text += "," + fmt_num(f.arrays.at(name).values[i]);
        text += "\n";
      }
    io::write_text_atomic(dir + "/particles.csv", text);
    return dir + "/particles.csv";
  }
  if (format != "vtu" && format != "vtp")
    throw CompareError(fmt::format("format '{}': expected vtu, vtp or csv", format));
  std::string pvd = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    const Frame& f = s.frames[k];
    vtkNew<vtkPoints> pts;
    vtkNew<vtkCellArray> verts;
    for (std::size_t i = 0; i < f.size(); ++i) {
      pts->InsertNextPoint(f.points[i].data());
      const vtkIdType id = static_cast<vtkIdType>(i);
      verts->InsertNextCell(1, &id);
    }
    vtkNew<vtkIdTypeArray> ids;
    ids->SetName("id");
    for (auto v : f.node_id) ids->InsertNextValue(v);
    // The frame's time in the file itself too, so the files can be given without the .pvd.
    vtkNew<vtkDoubleArray> time_value;
    time_value->SetName("TimeValue");
    time_value->InsertNextValue(f.time);
    std::vector<vtkSmartPointer<vtkDoubleArray>> arrays;
    for (const auto& [name, arr] : f.arrays) {
      auto a = vtkSmartPointer<vtkDoubleArray>::New();
      a->SetName(name.c_str());
      a->SetNumberOfComponents(arr.components);
      for (double v : arr.values) a->InsertNextValue(v);
      arrays.push_back(a);
    }
    const std::string name = fmt::format("particles_{:04d}.{}", k, format);
    const std::string path = dir + "/" + name;
    vtkSmartPointer<vtkPointSet> ds;
    vtkSmartPointer<vtkXMLWriter> w;
    if (format == "vtp") {
      auto pd = vtkSmartPointer<vtkPolyData>::New();
      pd->SetVerts(verts);
      ds = pd;
      w = vtkSmartPointer<vtkXMLPolyDataWriter>::New();
    } else {
      auto ug = vtkSmartPointer<vtkUnstructuredGrid>::New();
      ug->SetCells(VTK_VERTEX, verts);
      ds = ug;
      w = vtkSmartPointer<vtkXMLUnstructuredGridWriter>::New();
    }
    ds->SetPoints(pts);
    ds->GetPointData()->AddArray(ids);
    ds->GetFieldData()->AddArray(time_value);
    for (auto& a : arrays) ds->GetPointData()->AddArray(a);
    w->SetFileName(path.c_str());
    w->SetInputData(ds);
    w->Write();
    pvd += fmt::format("<DataSet timestep=\"{:.17g}\" part=\"0\" file=\"{}\"/>\n", f.time, name);
  }
  pvd += "</Collection>\n</VTKFile>\n";
  io::write_text_atomic(dir + "/particles.pvd", pvd);
  return dir + "/particles.pvd";
}

}  // namespace sphfem::compare
