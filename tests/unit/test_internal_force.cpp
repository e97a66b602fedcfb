// The gathered internal force of sph/total_lagrangian.cpp equals Eq. (17) written out with the
// materialised corrected gradients, T_a = sum_b V_b P_b g_a(X_b), for arbitrary stresses.
#include <gtest/gtest.h>

#include <random>

#include "common/test_scenes.h"
#include "sph/total_lagrangian.h"

using namespace sphfem;

template <int dim>
void check_against_eq17(const std::string& correction)
{
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(dim, 0.05),
                                                    {"initial.position_jitter=0.2", "sph.correction=" + correction});
  const NodeSet<dim> nodes = build_node_set<dim>(scene);
  sph::TotalLagrangianSolid<dim, materials::NeoHookean> solid(
      scene, nodes, materials::NeoHookean(scene.material.shear_modulus, scene.material.bulk_modulus));
  const auto& rg = solid.gradients();
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1e5, 1e5);
  for (std::size_t a = 0; a < nodes.size(); ++a) {
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j) solid.P[a](i, j) = u(rng);
    solid.set_stress(a, solid.P[a]);  // P_a and Q_a = V_a P_a L_a, as deformation_and_stress sets them
  }
  solid.accelerations();
  double worst = 0.0, scale = 0.0;
  for (std::size_t a = 0; a < nodes.size(); ++a) {
    Eigen::Matrix<double, dim, 1> T = Eigen::Matrix<double, dim, 1>::Zero();
    for (auto k = rg.rows.offset[a]; k < rg.rows.offset[a + 1]; ++k) {
      const std::size_t b = rg.rows.index[k];
      for (auto kb = rg.rows.offset[b]; kb < rg.rows.offset[b + 1]; ++kb)
        if (rg.rows.index[kb] == static_cast<int>(a)) T += nodes.volume[b] * solid.P[b] * rg.gradient(b, kb, nodes.X);
    }
    const Eigen::Matrix<double, dim, 1> expected = -T / solid.mass[a];
    worst = std::max(worst, (solid.acc[a] - expected).norm());
    scale = std::max(scale, expected.norm());
  }
  EXPECT_LT(worst, 1e-12 * scale);  // same sums in another order: round-off only
}

TEST(InternalForce, GatherEqualsEq17Corrected3D) { check_against_eq17<3>("corrected"); }
TEST(InternalForce, GatherEqualsEq17Corrected2D) { check_against_eq17<2>("corrected"); }
TEST(InternalForce, GatherEqualsEq17Plain3D) { check_against_eq17<3>("none"); }
