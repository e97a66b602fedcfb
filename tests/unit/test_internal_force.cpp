// The gathered internal force of sph/total_lagrangian.cpp equals Eq. (17) written out with the
// materialised corrected gradients, T_a = sum_b V_b P_b g_a(X_b), for arbitrary stresses.
#include <gtest/gtest.h>

#include <cmath>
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

// Runaway detection (issue 7): a particle whose neighbourhood is inverted stops the step with an
// InstabilityError naming the step, the time, the particle and det F <= 0; a NaN position names a
// non-finite F.
template <int dim>
void check_inverted_particle_is_named(double value)
{
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(dim, 0.05));
  const NodeSet<dim> nodes = build_node_set<dim>(scene);
  sph::TotalLagrangianSolid<dim, materials::NeoHookean> solid(
      scene, nodes, materials::NeoHookean(scene.material.shear_modulus, scene.material.bulk_modulus));
  const std::size_t victim = nodes.size() / 2;
  for (std::size_t a = 0; a < nodes.size(); ++a) solid.x[a] = nodes.X[a];
  // Mirror the body in the plane x = X_victim: det F = -1 at every particle.
  if (std::isnan(value))
    solid.x[victim][0] = value;
  else
    for (std::size_t a = 0; a < nodes.size(); ++a) solid.x[a][0] = 2.0 * nodes.X[victim][0] - nodes.X[a][0];
  try {
    solid.advance(7, 0.25, 0.0);
    FAIL() << "no InstabilityError";
  } catch (const InstabilityError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("unstable at step 7 (t = 2.500000e-01 s): particle "), std::string::npos) << msg;
    EXPECT_NE(msg.find(std::isnan(value) ? "a non-finite F" : "det F <= 0"), std::string::npos) << msg;
  }
}

TEST(RunawayDetection, InvertedParticleIsNamed3D) { check_inverted_particle_is_named<3>(0.0); }
TEST(RunawayDetection, InvertedParticleIsNamed2D) { check_inverted_particle_is_named<2>(0.0); }
TEST(RunawayDetection, NonFinitePositionIsNamed3D) { check_inverted_particle_is_named<3>(std::nan("")); }
