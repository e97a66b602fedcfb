// The FE reference's element-by-element stable step (fem_reference/explicit_solid.h, "Time";
// issue 13): alpha min_e l_e / c_e with l_e = v_e / A_e,max of the current shape.
#include <gtest/gtest.h>

#include <cmath>

#include "cases/node_set.h"
#include "common/test_scenes.h"
#include "fem_reference/explicit_solid.h"
#include "materials/neo_hookean.h"

using namespace sphfem;

TEST(FemStableStep, SquashedElementsScaleTheStepBySquashFactor)
{
  // A box of cubes (edge a = 0.05 m) squashed along y by a factor s, F = diag(1, s, 1): each
  // element is a x s a x a, v_e / A_max = a^3 s / a^2 = a s, so dt(s) = alpha a s / c(s) with
  // rho0 c(s)^2 the wave modulus of the squashed state (materials/wave_speed.h, written out by hand:
  // J = s, b = diag(1, s^2, 1)). The mean-dilatation F-bar leaves a homogeneous F unchanged.
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(3, 0.05));
  const NodeSet<3> nodes = build_node_set<3>(scene);
  const double mu = scene.material.shear_modulus, kappa = scene.material.bulk_modulus, rho = scene.material.density;
  const materials::NeoHookean law(mu, kappa);
  fem::ExplicitSolid<3, materials::NeoHookean> s(scene, nodes, law);
  const double a = 0.05;
  ASSERT_NEAR(nodes.min_edge_length, a, 1e-12);
  for (double f : {1.0, 0.7, 0.3, 0.1}) {
    Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
    F(1, 1) = f;
    for (std::size_t i = 0; i < nodes.size(); ++i) s.x[i] = F * nodes.X[i];
    s.internal_forces(false);
    const double Jm23 = std::pow(f, -2.0 / 3.0), m = (2.0 + f * f) / 3.0;
    const double dev = std::sqrt(2.0 * (1.0 - m) * (1.0 - m) + (f * f - m) * (f * f - m));
    const double M = kappa + 4.0 / 3.0 * mu * Jm23 * m + (4.0 / 3.0 + std::sqrt(2.0 / 3.0)) * mu * Jm23 * dev +
                     0.5 * kappa * (f * f - 1.0);
    const double expected = s.courant() * a * f / std::sqrt(M / rho);
    // 1e-10: the face areas and volume of exact boxes, and the law at an exact F, up to rounding.
    EXPECT_NEAR(s.current_stable_dt(), expected, 1e-10 * expected) << "squash " << f;
  }
}
