// Where the stable step is set (io/step_limit.h, summary.json `step_limit`), both solid solvers, on
// the shipped Taylor bar at the coarsest level of its study (R/2.5). Two kinds of check:
//  - physics, from outside the code: a bar hitting a rigid wall is most compressed at the centre of
//    its impact face (Taylor 1948; Wilkins & Guinan 1973, the strain peaks on the axis at the wall),
//    and every Lagrangian step rule shrinks with the compression (c_L ~ c / lambda, an element's
//    l_e ~ lambda dx), so the particle / element that sets the step must sit on the axis at the base
//    once the impact has flattened the face;
//  - the record against the step it explains: its stable_dt_s is the rule applied to the step's own
//    max-reduction (current_stable_dt), so an argmax that is not the max would show here.
// The FE half needs deal.II (SPHFEM_HAVE_DEALII); the SPH half builds and runs without it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cases/scene.h"
#include "sph/total_lagrangian.h"
#ifdef SPHFEM_HAVE_DEALII
#include "fem_reference/explicit_solid.h"
#endif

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
  // Asked again on the same state, the solver names the particle the summary names.
  EXPECT_EQ(rec.index, static_cast<long>(a));
}

#ifdef SPHFEM_HAVE_DEALII
TEST(StepLimit, FemTaylorBarCoarsestFirst20usIsSetAtTheImpactCentreByTheStepsOwnMaximum)
{
  // The shipped case at its coarsest study level, cut at 20 us (the face is flattened by then; the
  // whole FE run is 6 800 steps): the subject is the record, not the late-time state.
  const Scene scene = load_scene(kCase, {"discretisation.spacing=0.00128", "time.end=20e-6"});
  const NodeSet<3> nodes = build_node_set<3>(scene);
  const auto law = std::get<materials::J2Plasticity>(materials::make_solid_material(scene.material));
  fem::ExplicitSolid<3, materials::J2Plasticity> solid(scene, nodes, law);
  const nlohmann::json j = solid.run(quiet_run("sphfem_test_step_limit_fem"));
  ASSERT_EQ(j["status"], "completed");
  ASSERT_TRUE(j.contains("step_limit")) << j.dump(1);
  const nlohmann::json& s = j["step_limit"];
  const std::size_t c = s["cell"].get<std::size_t>();
  const auto& geom = solid.geometry();
  ASSERT_LT(c, geom.n_cells);

  // Physics: the element has a vertex at the impact centre (base and axis).
  bool centre = false;
  for (int v = 0; v < 8; ++v) {
    const std::size_t node = static_cast<std::size_t>(geom.cell_nodes[c * 8 + v]);
    centre = centre || (nodes.has(node, NodeTag::base) && nodes.has(node, NodeTag::axis));
  }
  EXPECT_TRUE(centre) << s.dump();
  // Compressed: its current length l_e = v_e / A_e,max is under half the same cell's undeformed one
  // (computed here from the reference vertices: the reference volume over the largest face area,
  // a face's area half its diagonals' cross product, as the solver's rule defines l_e).
  double a_max = 0.0;
  for (int b = 0; b < 3; ++b)
    for (int side = 0; side < 2; ++side) {
      const int b1 = 1 << ((b + 1) % 3), b2 = 1 << ((b + 2) % 3), v00 = side << b;
      auto X = [&](int v) { return nodes.X[static_cast<std::size_t>(geom.cell_nodes[c * 8 + v])]; };
      a_max = std::max(a_max, 0.5 * (X(v00 | b1 | b2) - X(v00)).cross(X(v00 | b2) - X(v00 | b1)).norm());
    }
  const double l_ref = geom.cell_volume[c] / a_max;
  std::printf("FE Taylor R/2.5 at 20 us: step set by cell %zu, l_e %.4g m (undeformed %.4g m), c_e %.5g m/s, "
              "stable dt %.4g s\n", c, s["length_m"].get<double>(), l_ref, s["wave_speed_m_s"].get<double>(),
              s["stable_dt_s"].get<double>());
  EXPECT_LT(s["length_m"].get<double>(), 0.5 * l_ref) << s.dump() << " (undeformed l_e " << l_ref << " m)";
  // The spatial speed stays near c0 (the current length carries the compression, not the speed):
  // within the J2 wave modulus's range at these pressures (materials/wave_speed.h), 0.8-1.2 c0.
  const double c0 = std::sqrt(law.p_wave_modulus() / scene.material.density);
  EXPECT_GT(s["wave_speed_m_s"].get<double>(), 0.8 * c0);
  EXPECT_LT(s["wave_speed_m_s"].get<double>(), 1.2 * c0);

  // The record reproduces the step's reduction exactly (the stored rate of the last force pass).
  EXPECT_EQ(s["stable_dt_s"].get<double>(), solid.current_stable_dt());
  EXPECT_EQ(solid.step_limit().rate, solid.wave_rate_max());
}

#endif  // SPHFEM_HAVE_DEALII

}  // namespace
