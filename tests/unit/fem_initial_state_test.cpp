// Both solvers start from the same state (architecture.md, "one source of truth"): the FE
// reference's initial velocity, masses and fixed nodes equal the SPH solid's, bit for bit; and their
// first steps (the stable steps of the state F = I, docs/method.md "Time step") against the closed
// forms on a regular box.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "cases/initial_conditions.h"
#include "common/test_scenes.h"
#include "fem_reference/explicit_solid.h"
#include "sph/stable_step.h"
#include "sph/total_lagrangian.h"

using namespace sphfem;

namespace {

template <int dim>
void same_initial_state(const Scene& scene)
{
  const NodeSet<dim> nodes = build_node_set<dim>(scene);
  const materials::NeoHookean law(scene.material.shear_modulus, scene.material.bulk_modulus);
  sph::TotalLagrangianSolid<dim, materials::NeoHookean> sph_solid(scene, nodes, law);
  fem::ExplicitSolid<dim, materials::NeoHookean> fem_solid(scene, nodes, law);
  ASSERT_EQ(sph_solid.v.size(), fem_solid.v.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    for (int d = 0; d < dim; ++d) {
      ASSERT_EQ(fem_solid.v[i][d], sph_solid.v[i][d]) << "node " << i;  // exact: same arithmetic
      ASSERT_EQ(fem_solid.x[i][d], sph_solid.x[i][d]) << "node " << i;
    }
    ASSERT_EQ(fem_solid.mass[i], sph_solid.mass[i]) << "node " << i;
  }
  const auto fixed = fixed_node_mask<dim>(scene, nodes);
  EXPECT_EQ(fem_solid.fixed, fixed);
}

/// The stable steps at F = I for the elastic box of test_scenes.h: on a regular lattice of cubes
/// (squares) of edge 0.05 m (0.2 m / 4 = 1 m / 20), the FE element length v_e / A_max (area over the
/// longest edge in 2-D) is the edge, so dt = alpha 0.05 / c; the SPH step is alpha beta h0 / c with
/// h0 = 1.3 x 0.05 m, beta the corrected operator's dispersion factor and w the largest per-particle
/// operator weight (sph/stable_step.h, tests/unit/test_stable_step.cpp). c = sqrt((kappa + 4 mu / 3) / rho) is the dilatational wave speed
/// of the neo-Hookean law linearised about F = I (kappa = 1.67 MPa, mu = 0.3571 MPa, rho = 1100
/// kg/m^3: c = 44.17 m/s), in 2-D (plane strain) as in 3-D. alpha = 0.3: the box's time.courant.
template <int dim>
void eq13_time_step_on_a_regular_box()
{
  const double alpha = 0.3, spacing = 0.05, kappa = 1.67e6, mu = 0.3571e6, rho = 1100.0;
  const double c = std::sqrt((kappa + 4.0 * mu / 3.0) / rho);
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(dim, spacing));
  const NodeSet<dim> nodes = build_node_set<dim>(scene);
  const materials::NeoHookean law(scene.material.shear_modulus, scene.material.bulk_modulus);
  sph::TotalLagrangianSolid<dim, materials::NeoHookean> sph_solid(scene, nodes, law);
  fem::ExplicitSolid<dim, materials::NeoHookean> fem_solid(scene, nodes, law);
  // 1e-12 relative: the lattice edges are differences of coordinates 0.05 i computed as
  // size * i / div (a few ulp), the face areas and volumes products of them, c one square root.
  const double fe = alpha * spacing / c;
  EXPECT_NEAR(fem_solid.time_step(), fe, 1e-12 * fe) << dim << "-D";
  const double beta = sph::operator_step_factor<dim>(sph::KernelType::wendland_c2, 1.3);
  // The stiffest row's operator weight (sph/stable_step.h: Gershgorin, 1 in the bulk) scales c.
  const auto& w = sph_solid.operator_weights();
  const double sph_dt = alpha * beta * 1.3 * spacing / (c * std::sqrt(*std::max_element(w.begin(), w.end())));
  EXPECT_NEAR(sph_solid.time_step(), sph_dt, 1e-12 * sph_dt) << dim << "-D";
  for (const double got : {sph_solid.wave_speed(), fem_solid.wave_speed()}) EXPECT_NEAR(got, c, 1e-14 * c) << dim << "-D";
  EXPECT_NEAR(c, 44.17, 0.005);  // the number in the comment above: sqrt(2.1461e6 / 1100), to its 4 digits
}

}  // namespace

TEST(FemInitialState, TimeStepIsEq13InClosedFormOnARegularBox)
{
  eq13_time_step_on_a_regular_box<2>();
  eq13_time_step_on_a_regular_box<3>();
}

TEST(FemInitialState, RandomSpinningBoxMatchesSph3D)
{
  same_initial_state<3>(test_support::scene_from_toml(
      test_support::elastic_box_toml(3, 0.05),
      {"initial.velocity=[0.3, -0.1, 0.2]", "initial.random_velocity=0.5", "initial.angular_velocity=[0.3, -0.2, 1.5]",
       "initial.spin_centre=[0.1, 0.5, 0.1]", "initial.position_jitter=0.1", "initial.seed=17",
       "boundary.fixed=[\"base\"]"}));
}

TEST(FemInitialState, RandomSpinningBoxMatchesSph2D)
{
  same_initial_state<2>(test_support::scene_from_toml(
      test_support::elastic_box_toml(2, 0.02),
      {"initial.random_velocity=0.5", "initial.angular_velocity=[0, 0, 2.0]", "initial.spin_centre=[0.1, 0.5, 0]",
       "initial.position_jitter=0.1"}));
}

TEST(FemInitialState, CoarseOscillatingCylinderMatchesSph)
{
  same_initial_state<3>(load_scene(std::string(SPHFEM_SOURCE_DIR) + "/cases/oscillating_cylinder/case.toml",
                                   {"discretisation.spacing=0.16"}));
}
