// Where the stable step is set (io/step_limit.h, summary.json `step_limit`), both solid solvers, on
// the shipped Taylor bar at the coarsest level of its study (R/2.5). Two kinds of check:
//  - physics, from outside the code: a bar hitting a rigid wall is most compressed at the centre of
//    its impact face (Taylor 1948; Wilkins & Guinan 1973, the strain peaks on the axis at the wall),
//    and every Lagrangian step rule shrinks with the compression (c_L ~ c / lambda, an element's
//    l_e ~ lambda dx), so the particle / element that sets the step must sit on the axis at the base
//    once the impact has flattened the face;
//  - the record against the step it explains: its stable_dt_s is the rule applied to the step's own
//    max-reduction (current_stable_dt), so an argmax that is not the max would show here.
// The FE half: fem_step_limit_test.cpp (deal.II).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cases/scene.h"
#include "sph/total_lagrangian.h"

namespace {

using namespace sphfem;

const std::string kCase = std::string(SPHFEM_SOURCE_DIR) + "/cases/taylor_bar/case.toml";

RunOptions quiet_run(const std::string& name)
{
  RunOptions opt;
  opt.out_dir = (std::filesystem::temp_directory_path() / name).string();
  opt.quiet = true;
  std::filesystem::remove_all(opt.out_dir);
  return opt;
}

bool has_tag(const nlohmann::json& tags, const std::string& t)
{
  return std::find(tags.begin(), tags.end(), t) != tags.end();
}

TEST(StepLimit, SphTaylorBarCoarsestIsSetAtTheImpactCentreByTheStepsOwnMaximum)
{
  // The shipped case at its coarsest study level, whole run (the same run as TaylorBar.Coarse...).
  const Scene scene = load_scene(kCase, {"discretisation.spacing=0.00128"});
  const NodeSet<3> nodes = build_node_set<3>(scene);
  const auto law = std::get<materials::J2Plasticity>(materials::make_solid_material(scene.material));
  sph::TotalLagrangianSolid<3, materials::J2Plasticity> solid(scene, nodes, law);
  const nlohmann::json j = solid.run(quiet_run("sphfem_test_step_limit_sph"));
  ASSERT_EQ(j["status"], "completed");
  ASSERT_TRUE(j.contains("step_limit")) << j.dump(1);
  const nlohmann::json& s = j["step_limit"];
  const std::size_t a = s["particle"].get<std::size_t>();
  ASSERT_LT(a, nodes.size());

  std::printf("SPH Taylor R/2.5 at 80 us: step set by particle %zu, w %.3f, lambda_min %.4f, c_L %.5g m/s, stable "
              "dt %.4g s\n", a, s["operator_weight"].get<double>(), s["stretch_min"].get<double>(),
              s["lagrangian_wave_speed_m_s"].get<double>(), s["stable_dt_s"].get<double>());
  // Physics: the impact centre (tags from the node set, position from the reference cloud).
  EXPECT_TRUE(has_tag(s["tags"], "base") && has_tag(s["tags"], "axis")) << s.dump();
  EXPECT_EQ(s["reference_position_m"][1].get<double>(), 0.0) << s.dump();
  // Compressed far past any elastic state (|ln lambda| >> sigma_y / E = 0.3 %). A face widened
  // uniformly from R0 to R by isochoric flow would have the axial stretch (R0 / R)^2 everywhere; the
  // centre is the face's most compressed point (above), so lambda_min <= (R0 / R)^2 there. Asserted
  // as the weaker R0 / R (0.46 here against (R0 / R)^2 = 0.21): the discrete face's radius is known to
  // h / 2 only (TaylorBar.Coarse...), and the bound must hold for any correct discretisation.
  const double R = j["impact_radius_m"], R0 = scene.geometry.radius;
  EXPECT_LT(s["stretch_min"].get<double>(), R0 / R) << s.dump();

  // The record reproduces the step's reduction: the same particle weight, and the rule applied to
  // its rate is the solver's stable step of the final state. The J2 law is re-evaluated from the
  // committed history (committed_response), which returns the committed stress to rounding: 1e-12.
  EXPECT_EQ(s["operator_weight"].get<double>(), solid.operator_weights()[a]);
  EXPECT_NEAR(s["stable_dt_s"].get<double>(), solid.current_stable_dt(), 1e-12 * solid.current_stable_dt());
  const io::StepLimit rec = solid.step_limit();
  EXPECT_NEAR(rec.rate, solid.lagrangian_modulus_max(), 1e-12 * solid.lagrangian_modulus_max());
  // And it is the maximum: no particle's rate exceeds it by more than that rounding.
  EXPECT_EQ(rec.index, static_cast<long>(a));
}

}  // namespace
