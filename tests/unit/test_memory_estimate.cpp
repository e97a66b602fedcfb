// Memory preflight (issue 15 item 3, cases/memory_estimate.h): the analytic node counts equal the
// built node sets, the estimate is within 30 % of the peak resident set (VmHWM) of real runs, and a
// run that would not fit is refused naming the spacing, the estimate and what is available.
#include <gtest/gtest.h>

#include "common/sanitizer.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cases/memory_estimate.h"
#include "common/test_scenes.h"

using namespace sphfem;

namespace {

Scene shipped(const std::string& name, const std::vector<std::string>& sets = {})
{
  return load_scene(std::string(SPHFEM_SOURCE_DIR) + "/cases/" + name + "/case.toml", sets);
}

/// `sphfem run` of a shipped case for 2 steps at 1 thread; returns its summary entry.
nlohmann::json run_two_steps(const std::string& name, const std::string& solver, const std::string& sets)
{
  const std::string dir = fmt::format("memory_{}_{}", name, solver);
  const std::string cmd =
      fmt::format("OMP_NUM_THREADS=1 '{}' run '{}/cases/{}/case.toml' --solver {} --out {} --quiet --threads 1 "
                  "--max-steps 2 {} > {}.log 2>&1",
                  SPHFEM_BINARY, SPHFEM_SOURCE_DIR, name, solver, dir, sets, dir);
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream is(dir + "/summary.json");
  return nlohmann::json::parse(is)[solver];
}

}  // namespace

TEST(MemoryEstimate, CylinderNodeCountEqualsTheBuiltNodeSet)
{
  // Spacings that round the square, ring and axial divisions up and down, odd square divisions
  // made even, and the coarsest allowed (one ring).
  for (double h : {0.16, 0.11, 0.08, 0.061, 0.05, 0.037, 0.03}) {
    const Scene s = shipped("oscillating_cylinder", {fmt::format("discretisation.spacing={}", h)});
    EXPECT_EQ(solid_node_count(s), static_cast<double>(build_node_set<3>(s).size())) << "spacing " << h;
  }
  const Scene tb = shipped("taylor_bar");
  EXPECT_EQ(solid_node_count(tb), static_cast<double>(build_node_set<3>(tb).size()));
}

TEST(MemoryEstimate, BoxNodeCountEqualsTheBuiltNodeSet)
{
  for (double h : {0.2, 0.07, 0.05, 0.033}) {
    const Scene s3 = test_support::scene_from_toml(test_support::elastic_box_toml(3, h));
    EXPECT_EQ(solid_node_count(s3), static_cast<double>(build_node_set<3>(s3).size())) << "3-D, spacing " << h;
    const Scene s2 = test_support::scene_from_toml(test_support::elastic_box_toml(2, h));
    EXPECT_EQ(solid_node_count(s2), static_cast<double>(build_node_set<2>(s2).size())) << "2-D, spacing " << h;
  }
  const Scene mms = shipped("mms_box");
  EXPECT_EQ(solid_node_count(mms), static_cast<double>(build_node_set<3>(mms).size()));
}

TEST(MemoryEstimate, NeighboursAreTheLatticePointsInTheSupport)
{
  // (4/3) pi q^3 - 1 and pi q^2 - 1 at q = 2 kappa: kappa = 1 gives 32.5 in 3-D (the oscillating
  // cylinder's measured mean is 32.5 at 17k nodes, 33.9 at 131k: surface particles have fewer).
  EXPECT_NEAR(lattice_neighbours(3, 2.0), 4.0 / 3.0 * M_PI * 8.0 - 1.0, 1e-12);
  EXPECT_NEAR(lattice_neighbours(2, 2.6), M_PI * 6.76 - 1.0, 1e-12);
  const MemoryEstimate e = estimate_memory(shipped("oscillating_cylinder"), "sph");
  EXPECT_NEAR(e.neighbours, 4.0 / 3.0 * M_PI * 8.0 - 1.0, 1e-12);  // smoothing_ratio = 1.0
}

TEST(MemoryEstimate, RefusesACaseThatDoesNotFitNamingSpacingEstimateAndAvailable)
{
  const Scene s = shipped("oscillating_cylinder", {"discretisation.spacing=1e-5"});
  const MemoryEstimate e = estimate_memory(s, "sph");
  // 32000 square and 16000 radial divisions, 324000 layers: 3.07e9 section nodes x 324001.
  EXPECT_NEAR(e.nodes, (32001.0 * 32001.0 + 16000.0 * 4 * 32000) * 324001.0, 1.0);
  AvailableMemory a;
  a.bytes = 24e9;
  a.source = "test";
  try {
    check_memory(s, e, a);
    FAIL() << "no CaseError";
  } catch (const CaseError& err) {
    const std::string m = err.what();
    EXPECT_NE(m.find("key 'discretisation.spacing' = 1e-05 m"), std::string::npos) << m;
    EXPECT_NE(m.find(format_bytes(e.bytes)), std::string::npos) << m;
    EXPECT_NE(m.find("24 GB available (test)"), std::string::npos) << m;
  }
  // The shipped resolution fits in 1 GB.
  a.bytes = 1e9;
  EXPECT_NO_THROW(check_memory(shipped("oscillating_cylinder"), estimate_memory(shipped("oscillating_cylinder"), "sph"), a));
}

TEST(MemoryEstimate, AvailableIsReadFromThisMachine)
{
  const AvailableMemory a = available_memory();
  EXPECT_TRUE(a.bytes > 0.0) << a.source;
  // /proc/meminfo exists on Linux: the source is MemAvailable or a smaller cgroup limit.
  EXPECT_TRUE(a.source.find("MemAvailable") != std::string::npos || a.source.find("cgroup") != std::string::npos)
      << a.source;
}

// Within 30 % (the brief of issue 15) of the measured peak resident set: the estimate's fixed part
// and per-node figures were measured on other sizes (memory_estimate.cpp), so this is a check of
// the model at a size it was not fitted to (0.03 m: 44581 nodes, 30 % of the peak per node).
TEST(MemoryEstimate, SphSolidWithin30PercentOfPeakRssAtSpacing003)
{
  SPHFEM_SKIP_RSS_UNDER_SANITIZER();
  const std::string sets = "--set discretisation.spacing=0.03 --set output.vtu=true";
  const nlohmann::json j = run_two_steps("oscillating_cylinder", "sph", sets);
  const Scene s = shipped("oscillating_cylinder", {"discretisation.spacing=0.03"});
  const MemoryEstimate e = estimate_memory(s, "sph");
  const double peak = j["peak_rss_bytes"].get<double>();
  std::printf("sph, %g nodes: estimate %s, measured peak %s\n", e.nodes, e.describe().c_str(),
              format_bytes(peak).c_str());
  EXPECT_EQ(e.nodes, j["n_nodes"].get<double>());
  EXPECT_NEAR(e.bytes / peak, 1.0, 0.3);
}

TEST(MemoryEstimate, TaylorBarSphWithin30PercentOfPeakRss)
{
  SPHFEM_SKIP_RSS_UNDER_SANITIZER();
  // J2 history and kappa = 1.3 (72.6 neighbours): the per-neighbour term at the shipped settings.
  const nlohmann::json j = run_two_steps("taylor_bar", "sph", "");
  const MemoryEstimate e = estimate_memory(shipped("taylor_bar"), "sph");
  const double peak = j["peak_rss_bytes"].get<double>();
  std::printf("taylor_bar sph: estimate %s, measured peak %s\n", e.describe().c_str(), format_bytes(peak).c_str());
  EXPECT_NEAR(e.bytes / peak, 1.0, 0.3);
}

#ifdef SPHFEM_HAVE_DEALII
TEST(MemoryEstimate, FemWithin30PercentOfPeakRssAtSpacing003)
{
  SPHFEM_SKIP_RSS_UNDER_SANITIZER();
  const nlohmann::json j = run_two_steps("oscillating_cylinder", "fem", "--set discretisation.spacing=0.03");
  const MemoryEstimate e = estimate_memory(shipped("oscillating_cylinder", {"discretisation.spacing=0.03"}), "fem");
  const double peak = j["peak_rss_bytes"].get<double>();
  std::printf("fem, %g nodes: estimate %s, measured peak %s\n", e.nodes, e.describe().c_str(),
              format_bytes(peak).c_str());
  EXPECT_NEAR(e.bytes / peak, 1.0, 0.3);
}
#endif
