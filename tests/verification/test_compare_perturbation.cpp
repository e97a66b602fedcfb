// compare/ on a stored solver output (issue 5): a short SPH run of the oscillating cylinder is
// copied to a second solver folder with a known perturbation -- one shifted node, a scaled
// field -- and `sphfem compare` must report exactly that error; copies whose node ids or initial
// positions differ must be refused with an error naming the file and the node. A free-flying body
// is compared with its analytic rigid translation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include <fmt/format.h>

#include "cases/scene.h"
#include "compare/centreline.h"
#include "compare/compare_runs.h"
#include "compare/node_matching.h"
#include "compare/series.h"
#include "io/atomic_file.h"
#include "io/vtu_series.h"

using namespace sphfem;
using namespace sphfem::compare;
namespace fs = std::filesystem;

namespace {

const std::string kCase = std::string(SPHFEM_SOURCE_DIR) + "/cases/oscillating_cylinder/case.toml";

std::string scratch(const std::string& name)
{
  const fs::path p = fs::temp_directory_path() / ("sphfem_test_compare_perturbation_" + name);
  fs::remove_all(p);
  return p.string();
}

/// Runs `sphfem run` on the cylinder at h = 0.16 m for 0.3 s (frames every 0.1 s).
void run_sph(const std::string& out, const std::string& extra = "")
{
  const std::string cmd = fmt::format(
      "\"{}\" run \"{}\" --solver sph --out \"{}\" --quiet --set discretisation.spacing=0.16 --set time.end=0.3 "
      "--set output.interval=0.1 {} > \"{}.log\" 2>&1",
      SPHFEM_BINARY, kCase, out, extra, out);
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

/// A frame read back, as the writer's frame (VTK hexahedron order back to lexicographic).
struct Writable {
  io::Frame frame;
  std::vector<std::int32_t> cells;
};
Writable writable(const Frame& f)
{
  Writable w;
  w.frame.points.resize(3 * f.size());
  for (std::size_t i = 0; i < f.size(); ++i)
    for (int d = 0; d < 3; ++d) w.frame.points[3 * i + d] = f.points[i][d];
  w.frame.node_id = f.node_id;
  for (const auto& [name, a] : f.arrays) w.frame.fields.push_back({name, a.components, a.values});
  static constexpr int perm[8] = {0, 1, 3, 2, 4, 5, 7, 6};  // an involution: VTK <-> lexicographic
  const int nv = f.nodes_per_cell;
  for (std::size_t c = 0; c < f.cells.size() / nv; ++c)
    for (int v = 0; v < nv; ++v) w.cells.push_back(static_cast<std::int32_t>(f.cells[c * nv + (nv == 8 ? perm[v] : v)]));
  w.frame.nodes_per_cell = nv;
  w.frame.cells = &w.cells;
  return w;
}

io::PointField& field(io::Frame& f, const std::string& name)
{
  for (auto& p : f.fields)
    if (p.name == name) return p;
  throw std::runtime_error("no field " + name);
}

/// Copies DIR/sph as DIR/fem, applying `edit(frame index, frame)` to every frame.
void clone_as_fem(const std::string& dir, const std::function<void(std::size_t, io::Frame&)>& edit)
{
  fs::remove_all(dir + "/fem");
  const Series s = read_pvd(dir + "/sph/frames/sph.pvd");
  io::VtuSeries out(dir + "/fem/frames", "fem");
  for (std::size_t k = 0; k < s.size(); ++k) {
    Writable w = writable(s.read(k));
    edit(k, w.frame);
    out.write(s.times[k], w.frame);
  }
  fs::copy_file(dir + "/sph/history.csv", dir + "/fem/history.csv");
}

}  // namespace

TEST(CompareStoredOutput, ShiftedNodeAndScaledFieldAreReportedExactly)
{
  const std::string dir = scratch("exact");
  run_sph(dir);
  const Frame f0 = read_vtu(dir + "/sph/frames/sph_00000.vtu");
  const std::size_t node = 200;  // a node in the interior of the column
  const Eigen::Vector3d delta(3e-3, -1e-3, 2e-3);
  const double scale = 1.0 + 0.01;
  // fem := sph with node 200 shifted by delta at t = 0.2 s (position and displacement) and every
  // von Mises stress scaled by 1.01.
  clone_as_fem(dir, [&](std::size_t k, io::Frame& f) {
    if (k == 2)
      for (int d = 0; d < 3; ++d) {
        f.points[3 * node + d] += delta[d];
        field(f, "displacement").values[3 * node + d] += delta[d];
      }
    for (auto& v : field(f, "von_mises_stress").values) v *= scale;
  });
  CompareOptions o;
  o.run_dir = dir;
  o.times = {0.1, 0.2};
  const nlohmann::json m = compare_runs(o);

  // Expected values from the node set the solver was given (cases/, not compare/).
  const Scene scene = load_scene(kCase, {"discretisation.spacing=0.16"});
  const NodeSet<3> ns = build_node_set<3>(scene);
  ASSERT_EQ(ns.size(), f0.size());
  double layer_volume = 0.0;
  for (std::size_t i = 0; i < ns.size(); ++i)
    if (std::abs(ns.X[i][1] - ns.X[node][1]) < 1e-9) layer_volume += ns.volume[i];
  const double dc = ns.volume[node] / layer_volume * delta.norm();  // centroid shift of that layer

  const auto& t1 = m["centreline"]["times"][1];
  EXPECT_NEAR(t1["time_s"].get<double>(), 0.2, 1e-12);
  EXPECT_NEAR(t1["max_distance_m"].get<double>(), dc, 1e-12 * dc + 1e-15);
  EXPECT_NEAR(t1["s_at_max_m"].get<double>(), ns.X[node][1], 1e-12);
  EXPECT_NEAR(t1["max_rel_length"].get<double>(), dc / 3.24, 1e-12);
  EXPECT_EQ(m["centreline"]["times"][0]["max_distance_m"].get<double>(), 0.0);

  bool seen_u = false, seen_vm = false;
  for (const auto& f : m["fields"]) {
    if (f["field"] == "displacement" && std::abs(f["time_s"].get<double>() - 0.2) < 1e-12) {
      seen_u = true;
      EXPECT_NEAR(f["linf_abs"].get<double>(), delta.norm(), 1e-12 * delta.norm());
      EXPECT_EQ(f["linf_node_id"].get<long>(), static_cast<long>(node));
      EXPECT_NEAR(f["l2_abs"].get<double>(), std::sqrt(ns.volume[node]) * delta.norm(), 1e-10 * delta.norm());
    }
    if (f["field"] == "von_mises_stress") {
      // |sph - 1.01 sph| / |1.01 sph| = 0.01 / 1.01 in both norms.
      seen_vm = true;
      EXPECT_NEAR(f["l2_rel"].get<double>(), 0.01 / 1.01, 1e-12);
      EXPECT_NEAR(f["linf_rel"].get<double>(), 0.01 / 1.01, 1e-12);
    }
    if (f["field"] == "velocity") {
      EXPECT_EQ(f["linf_abs"].get<double>(), 0.0);
    }
  }
  EXPECT_TRUE(seen_u);
  EXPECT_TRUE(seen_vm);
  EXPECT_TRUE(fs::exists(dir + "/metrics.json"));
  EXPECT_TRUE(fs::exists(dir + "/compare/centrelines.csv"));
}

TEST(CompareStoredOutput, RefusesOutputsWhoseIdsOrInitialPositionsDiffer)
{
  const std::string dir = scratch("refuse");
  run_sph(dir);
  CompareOptions o;
  o.run_dir = dir;
  // Renumbered node.
  clone_as_fem(dir, [](std::size_t, io::Frame& f) { f.node_id[57] = 100000; });
  try {
    compare_runs(o);
    FAIL() << "expected the node matching to be refused";
  } catch (const CompareError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("node matching refused"), std::string::npos) << msg;
    EXPECT_NE(msg.find("node_id 57"), std::string::npos) << msg;
    EXPECT_NE(msg.find("sph_00000.vtu"), std::string::npos) << msg;
    EXPECT_NE(msg.find("fem_00000.vtu"), std::string::npos) << msg;
  }
  // Moved initial position: the message names the node, both positions and the distance.
  clone_as_fem(dir, [](std::size_t k, io::Frame& f) {
    if (k == 0) f.points[3 * 12 + 0] += 0.01;
  });
  try {
    compare_runs(o);
    FAIL() << "expected the node matching to be refused";
  } catch (const CompareError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("node_id 12 starts at"), std::string::npos) << msg;
    EXPECT_NE(msg.find("distance 1.000e-02 m"), std::string::npos) << msg;
  }
  // And the command line says so with exit code 2 (bad input).
  const std::string cmd = fmt::format("\"{}\" compare \"{}\" > \"{}/cli.log\" 2>&1", SPHFEM_BINARY, dir, dir);
  const int rc = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 2) << rc;
}

TEST(CompareStoredOutput, FreeFlightMatchesTheAnalyticRigidTranslation)
{
  // No fixed nodes: the body translates rigidly at v0, x(X, t) = X + v0 t exactly (Eq. 9 with
  // T_a = 0 for a rigid motion). The analytic series is written as the reference.
  const std::string dir = scratch("free_flight");
  run_sph(dir, "--set \"boundary.fixed=[]\"");
  const Eigen::Vector3d v0(1.88, 0.0, 0.0);
  clone_as_fem(dir, [&](std::size_t k, io::Frame& f) {
    const double t = 0.1 * k;
    const auto& u = field(f, "displacement").values;
    for (std::size_t i = 0; i < f.node_id.size(); ++i)
      for (int d = 0; d < 3; ++d) {
        const double X = f.points[3 * i + d] - u[3 * i + d];
        f.points[3 * i + d] = X + v0[d] * t;
      }
    for (std::size_t i = 0; i < f.node_id.size(); ++i)
      for (int d = 0; d < 3; ++d) {
        field(f, "displacement").values[3 * i + d] = v0[d] * t;
        field(f, "velocity").values[3 * i + d] = v0[d];
      }
  });
  CompareOptions o;
  o.run_dir = dir;
  o.times = {0.1, 0.2, 0.3};
  o.write = false;
  const nlohmann::json m = compare_runs(o);
  EXPECT_LT(m["centreline"]["max_rel_length"].get<double>(), 1e-12);
  for (const auto& f : m["fields"])
    if (f["field"] == "displacement" || f["field"] == "velocity") {
      EXPECT_LT(f["linf_rel"].get<double>(), 1e-10) << f;
    }
}
