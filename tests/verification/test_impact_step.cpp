// The step of an impact (sph/stable_step.h, "strain increment"; issue 13 item 2): a state-based
// step sees the impact only after it has happened, so the shipped Taylor bar's first step used to be
// the undeformed bar's (the wall then stopped the contact layer while the next one ran 5 % of a
// spacing into it in one step) and the impact radius was set off in the first microseconds (+0.63 %
// at 5 us at R/2.5, +0.5 % at 1 us at R/5 with alpha 1.0; docs/method.md, "Time step"). The check is
// a step-convergence one, from outside the rule: the shipped step must give the impact what a run
// at a quarter of it (both bounds, alpha and epsilon, divided by 4) gives, within the 0.2 % the
// issue asks of the Taylor bar's headline metrics.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cases/scene.h"
#include "sph/stable_step.h"
#include "sph/total_lagrangian.h"

namespace {

using namespace sphfem;

nlohmann::json run_taylor(const std::vector<std::string>& overrides, const std::string& name)
{
  const Scene scene = load_scene(std::string(SPHFEM_SOURCE_DIR) + "/cases/taylor_bar/case.toml", overrides);
  const NodeSet<3> nodes = build_node_set<3>(scene);
  const auto law = std::get<materials::J2Plasticity>(materials::make_solid_material(scene.material));
  sph::TotalLagrangianSolid<3, materials::J2Plasticity> solid(scene, nodes, law);
  RunOptions opt;
  opt.out_dir = (std::filesystem::temp_directory_path() / name).string();
  opt.quiet = true;
  std::filesystem::remove_all(opt.out_dir);
  return solid.run(opt);
}

TEST(ImpactStep, SphTaylorBarCoarsestFirst5usMatchesAQuarterOfTheStep)
{
  // The shipped case at the coarsest level of its study (R/2.5), cut to the first 5 us of the impact.
  const std::vector<std::string> level = {"discretisation.spacing=0.00128", "time.end=5e-6"};
  const nlohmann::json shipped = run_taylor(level, "sphfem_test_impact_step");
  std::vector<std::string> quarter = level;
  quarter.push_back("time.courant=" + std::to_string(sph::kSphCourant / 4.0));
  quarter.push_back("time.strain_increment=" + std::to_string(sph::kSphStrainIncrement / 4.0));
  const nlohmann::json fine = run_taylor(quarter, "sphfem_test_impact_step_quarter");
  ASSERT_EQ(shipped["status"], "completed");
  ASSERT_EQ(fine["status"], "completed");
  const double r = shipped["impact_radius_m"], r_fine = fine["impact_radius_m"];
  const double l = shipped["final_length_m"], l_fine = fine["final_length_m"];
  std::printf("Taylor R/2.5 at 5 us: impact radius %.6g m (quarter step %.6g, %+.3f %%), length %.6g m (%.6g), "
              "steps %d / %d, %d set by the strain-increment bound\n",
              r, r_fine, 100.0 * (r / r_fine - 1.0), l, l_fine, shipped["n_steps"].get<int>(),
              fine["n_steps"].get<int>(), shipped["steps_set_by_strain_increment"].get<int>());
  EXPECT_LT(shipped["n_steps"].get<int>(), fine["n_steps"].get<int>());  // the two runs differ in step
  EXPECT_NEAR(r / r_fine, 1.0, 2e-3);  // the 0.2 % on the Taylor bar's headline metrics
  EXPECT_NEAR(l / l_fine, 1.0, 2e-3);
  // The impact's first step is the wall's bound (sph/rigid_wall.h, contact_rate): the base layer
  // touches the wall at t = 0 at 227 m/s, so dt_1 <= epsilon dx / 227 m/s, dx the mean spacing.
  const double dx = shipped["spacing_m"];
  EXPECT_LE(shipped["dt_s"].get<double>(), sph::kSphStrainIncrement * dx / 227.0 * (1.0 + 1e-12));
}

}  // namespace
