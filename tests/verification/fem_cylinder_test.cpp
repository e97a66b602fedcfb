// The oscillating cylinder (Bonet et al. 2004, Sec. 6.2) runs with the FE reference on the SPH
// run's nodes (issue 3): both outputs' first VTU frames have identical node_id arrays, initial
// positions and initial velocities, the frames and history rows land on identical times, and the
// history.csv files have the same columns.
#include <gtest/gtest.h>
#include <omp.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>

#include "common/test_scenes.h"
#include "fem_reference/explicit_solid.h"
#include "sph/total_lagrangian.h"

using namespace sphfem;

/// The suite runs one thread per test (ctest -j shares the cores; OpenMP barriers on an
/// oversubscribed machine cost milliseconds). Results do not depend on the thread count
/// (tests/unit/fem_patch_test.cpp, ThreadCountDoesNotChangeResults).
struct SingleThread {
  int previous = omp_get_max_threads();
  SingleThread() { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(previous); }
};

namespace {

/// One DataArray of a VTK XML file written with raw appended data (io/vtu_series.cpp: appended,
/// not encoded, not compressed, UInt32 headers), as bytes.
std::vector<char> vtu_array(const std::string& path, const std::string& name)
{
  std::ifstream is(path, std::ios::binary);
  if (!is) throw std::runtime_error("cannot open " + path);
  const std::string file((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  if (file.find("header_type=\"UInt32\"") == std::string::npos) throw std::runtime_error("expected UInt32 headers");
  const std::size_t tag = file.find("Name=\"" + name + "\"");
  if (tag == std::string::npos) throw std::runtime_error("no array " + name + " in " + path);
  const std::size_t end = file.find('>', tag);
  std::smatch m;
  const std::string attributes = file.substr(tag, end - tag);
  if (!std::regex_search(attributes, m, std::regex("offset=\"([0-9]+)\""))) throw std::runtime_error("no offset");
  const std::size_t offset = std::stoul(m[1]);
  const std::size_t data = file.find('_', file.find("<AppendedData encoding=\"raw\">")) + 1;
  std::uint32_t bytes = 0;
  std::memcpy(&bytes, file.data() + data + offset, sizeof bytes);
  return std::vector<char>(file.begin() + data + offset + sizeof bytes, file.begin() + data + offset + sizeof bytes + bytes);
}

std::vector<double> pvd_times(const std::string& path)
{
  std::ifstream is(path);
  const std::string text((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  std::vector<double> t;
  const std::regex re("timestep=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
    t.push_back(std::stod((*it)[1]));
  return t;
}

}  // namespace

TEST(FemCylinder, CoarseCylinderRunsOnTheSphNodesWithTheSameClock)
{
  const SingleThread one_thread;
  const Scene scene = load_scene(std::string(SPHFEM_SOURCE_DIR) + "/cases/oscillating_cylinder/case.toml",
                                 {"discretisation.spacing=0.16", "time.end=0.05"});
  const std::string dir = "fem_cylinder_pairing";
  std::filesystem::remove_all(dir);
  RunOptions opt;
  opt.out_dir = dir;
  opt.quiet = true;
  // To 0.05 s, five output intervals: each solver takes its own stable step (docs/method.md, "Time
  // step"), the outputs land on the same times.
  const auto js = sph::run_sph_solid<3>(scene, opt);
  const auto jf = fem::run_fem_solid<3>(scene, opt);
  EXPECT_EQ(js["n_nodes"], jf["n_nodes"]);
  EXPECT_EQ(js["tip_node"], jf["tip_node"]);
  EXPECT_EQ(jf["status"], "completed");
  // One hexahedron per cell of the shared node set, no more, no less.
  EXPECT_EQ(jf["n_elements"].get<std::size_t>(), build_node_set<3>(scene).cells.size());
  EXPECT_EQ(jf["volumetric"], "mean_dilatation");
  for (const char* key : {"wall_s", "ns_per_element_step", "energy_error_rel", "momentum_drift_rel",
                          "angular_momentum_drift_rel", "n_steps"})
    EXPECT_TRUE(jf.contains(key)) << key;

  // First frames: node ids, reference positions and initial velocities identical, byte for byte.
  const std::string f_sph = dir + "/sph/frames/sph_00000.vtu", f_fem = dir + "/fem/frames/fem_00000.vtu";
  for (const char* array : {"node_id", "Points", "velocity", "displacement"})
    EXPECT_EQ(vtu_array(f_sph, array), vtu_array(f_fem, array)) << array;
  const auto ids = vtu_array(f_fem, "node_id");
  ASSERT_EQ(ids.size(), 8 * jf["n_nodes"].get<std::size_t>());
  for (std::size_t i = 0; i < ids.size() / 8; ++i) {
    std::int64_t id;
    std::memcpy(&id, ids.data() + 8 * i, 8);
    ASSERT_EQ(id, static_cast<std::int64_t>(i));  // node_id == particle id == deal.II vertex index
  }

  // Same clock: frames and history rows at the same times.
  const auto ts = pvd_times(dir + "/sph/frames/sph.pvd"), tf = pvd_times(dir + "/fem/frames/fem.pvd");
  ASSERT_EQ(ts.size(), tf.size());
  ASSERT_GE(tf.size(), 3u);
  for (std::size_t k = 0; k < ts.size(); ++k) EXPECT_EQ(ts[k], tf[k]);
  const auto hs = test_support::read_csv(dir + "/sph/history.csv"), hf = test_support::read_csv(dir + "/fem/history.csv");
  EXPECT_EQ(hs.columns, hf.columns);
  EXPECT_EQ(hs.column("time_s"), hf.column("time_s"));
}
