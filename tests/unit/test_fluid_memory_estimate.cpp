// Memory preflight of fluid scenes (issue 15 item 3, cases/memory_estimate.h): the analytic
// particle counts (fluid block less the obstacle, wall slabs, obstacle rings) equal what
// sph/fluid/fluid_setup.cpp builds, for every shipped fluid case and other spacings; the estimate
// is within 30 % of the peak resident set of a real run.
#include <gtest/gtest.h>

#include "common/sanitizer.h"

#include <cstdlib>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cases/memory_estimate.h"
#include "sph/fluid/fluid_setup.h"

using namespace sphfem;

namespace {

Scene shipped(const std::string& name, const std::vector<std::string>& sets = {})
{
  return load_scene(std::string(SPHFEM_SOURCE_DIR) + "/cases/" + name + "/case.toml", sets);
}

void expect_counts_equal_built(const Scene& s, const std::string& what)
{
  const FluidCounts c = fluid_particle_count(s);
  std::size_t n_fluid = 0, n = 0;
  int layers = 0;
  if (s.dimension == 3) {
    const auto f = sph::fluid::build_fluid_setup<3>(s);
    n_fluid = f.n_fluid, n = f.x.size(), layers = f.wall_layers;
  } else {
    const auto f = sph::fluid::build_fluid_setup<2>(s);
    n_fluid = f.n_fluid, n = f.x.size(), layers = f.wall_layers;
  }
  EXPECT_EQ(c.fluid, static_cast<double>(n_fluid)) << what;
  EXPECT_EQ(c.total(), static_cast<double>(n)) << what;
  EXPECT_EQ(c.wall_layers, layers) << what;
}

}  // namespace

TEST(FluidMemoryEstimate, ParticleCountsEqualTheBuiltSetUpForEveryShippedCase)
{
  for (const char* name : {"dam_break_2d", "dam_break_cylinder", "hydrostatic_column", "poiseuille", "taylor_green"})
    expect_counts_equal_built(shipped(name), name);
}

TEST(FluidMemoryEstimate, CylinderObstacleCountsAtOtherSpacingsAndRatios)
{
  // The obstacle cuts the block lattice (fluid count) and holds the rings (boundary count); the
  // spacings move lattice points across the circle and change the number of ring layers.
  for (double h : {0.05, 0.0333, 0.0213})
    for (double kappa : {1.0, 1.6})
      expect_counts_equal_built(shipped("dam_break_cylinder", {fmt::format("discretisation.spacing={}", h),
                                                               fmt::format("sph.smoothing_ratio={}", kappa)}),
                                fmt::format("dam_break_cylinder at {} m, kappa {}", h, kappa));
  // The obstacle's centre moved off the lattice's symmetry, and the fluid block reaching it.
  expect_counts_equal_built(shipped("dam_break_cylinder", {"discretisation.spacing=0.03", "obstacle.centre=[0.31, 0.0, 0.2]",
                                                           "fluid.block_size=[0.5, 0.3, 0.61]"}),
                            "dam_break_cylinder, obstacle in the block");
}

TEST(FluidMemoryEstimate, OpenTopAndPeriodicWallsAtOtherSpacings)
{
  for (double h : {0.01, 0.0073, 0.005}) expect_counts_equal_built(shipped("dam_break_2d", {fmt::format("discretisation.spacing={}", h)}), "dam_break_2d");
  for (double h : {2.0e-5, 3.3e-5}) expect_counts_equal_built(shipped("poiseuille", {fmt::format("discretisation.spacing={}", h)}), "poiseuille");
}

TEST(FluidMemoryEstimate, DamBreakCylinderWithin30PercentOfPeakRssAtSpacing002)
{
  SPHFEM_SKIP_RSS_UNDER_SANITIZER();
  // 0.02 m: 56k particles, between the two sizes the constants were fitted on.
  const std::string dir = "memory_fluid_dbc";
  const std::string cmd = fmt::format("OMP_NUM_THREADS=1 '{}' run '{}/cases/dam_break_cylinder/case.toml' --out {} "
                                      "--quiet --threads 1 --max-steps 2 --set discretisation.spacing=0.02 > {}.log 2>&1",
                                      SPHFEM_BINARY, SPHFEM_SOURCE_DIR, dir, dir);
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream is(dir + "/summary.json");
  const nlohmann::json j = nlohmann::json::parse(is)["sph"];
  const MemoryEstimate e = estimate_memory(shipped("dam_break_cylinder", {"discretisation.spacing=0.02"}), "sph");
  const double peak = j["peak_rss_bytes"].get<double>();
  std::printf("fluid: estimate %s, measured peak %s\n", e.describe().c_str(), format_bytes(peak).c_str());
  EXPECT_EQ(e.nodes, j["n_particles"].get<double>());
  EXPECT_EQ(e.fluid, j["n_fluid"].get<double>());
  EXPECT_NEAR(e.bytes / peak, 1.0, 0.3);
}
