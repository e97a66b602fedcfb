// Where the stable step is set (io/step_limit.h, summary.json `step_limit`), both solid solvers, on
// the shipped Taylor bar at the coarsest level of its study (R/2.5). Two kinds of check:
//  - physics, from outside the code: a bar hitting a rigid wall is most compressed at the centre of
//    its impact face (Taylor 1948; Wilkins & Guinan 1973, the strain peaks on the axis at the wall),
//    and every Lagrangian step rule shrinks with the compression (c_L ~ c / lambda, an element's
//    l_e ~ lambda dx), so the particle / element that sets the step must sit on the axis at the base
//    once the impact has flattened the face;
//  - the record against the step it explains: its stable_dt_s is the rule applied to the step's own
//    max-reduction (current_stable_dt), so an argmax that is not the max would show here.
// The SPH half: test_step_limit.cpp (builds without deal.II).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cases/scene.h"
#include "fem_reference/explicit_solid.h"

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

}  // namespace
