// Boundary conditions of the FE reference (issue 3): the rigid frictionless wall (kinematic
// node-on-plane contact on the normal component, released when the node moves away), gravity,
// and fixed nodes.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>

#include "common/test_scenes.h"
#include "fem_reference/explicit_solid.h"

using namespace sphfem;

namespace {

struct SingleThread {  // as in fem_dynamics_test.cpp
  int previous = omp_get_max_threads();
  SingleThread() { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(previous); }
};

template <int dim>
Eigen::Matrix<double, dim, 1> momentum(const fem::ExplicitSolid<dim, materials::NeoHookean>& s)
{
  Eigen::Matrix<double, dim, 1> p = Eigen::Matrix<double, dim, 1>::Zero();
  for (std::size_t i = 0; i < s.x.size(); ++i) p += s.mass[i] * s.v[i];
  return p;
}

template <int dim>
double kinetic(const fem::ExplicitSolid<dim, materials::NeoHookean>& s)
{
  double k = 0.0;
  for (std::size_t i = 0; i < s.x.size(); ++i) k += 0.5 * s.mass[i] * s.v[i].squaredNorm();
  return k;
}

/// The elastic column of the wall tests (0.2 x 1 x 0.2 m, standing on the plane y = 0 and moving
/// into it obliquely; normal (0, 1, 0) into the body) with the given boundary.wall_contact.
Scene wall_column_scene(const std::string& contact)
{
  return test_support::scene_from_toml(
      test_support::elastic_box_toml(3, 0.05),
      {"initial.velocity=[0.3, -1.0, 0.1]", "boundary.wall=true", "boundary.wall_point=[0, 0, 0]",
       "boundary.wall_normal=[0, 1, 0]", "boundary.wall_contact=\"" + contact + "\"", "time.end=0.2"});
}

}  // namespace

TEST(FemBoundary, RigidWallImpactAndRebound)
{
  const SingleThread one_thread;
  // An elastic column (0.2 x 1 x 0.2 m) standing on the plane y = 0 and moving into it obliquely;
  // the plane's normal (0, 1, 0) points into the body. One wave transit 2L/c ~ 0.045 s.
  const Scene scene = wall_column_scene("unilateral");
  const NodeSet<3> nodes = build_node_set<3>(scene);
  fem::ExplicitSolid<3, materials::NeoHookean> s(scene, nodes,
                                                  materials::NeoHookean(scene.material.shear_modulus,
                                                                        scene.material.bulk_modulus));
  const double dt = s.time_step();
  s.internal_forces(false);
  s.accelerations();
  const Eigen::Vector3d p0 = momentum(s);
  const double E0 = kinetic(s) + s.strain_energy();
  bool released = false;
  const long n_steps = static_cast<long>(std::ceil(scene.time.end / dt));
  for (long k = 1; k <= n_steps; ++k) {
    s.step(dt);
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      ASSERT_GE(s.x[i][1], 0.0) << "node " << i << " behind the wall at step " << k;  // exact: projected
    }
    // Frictionless: the wall changes normal components only, so the tangential momentum is
    // conserved to rounding (1e-12 of |p0|).
    const Eigen::Vector3d p = momentum(s);
    ASSERT_NEAR(p[0], p0[0], 1e-12 * p0.norm());
    ASSERT_NEAR(p[2], p0[2], 1e-12 * p0.norm());
    if (p[1] > 0.0 && std::all_of(s.x.begin(), s.x.end(), [](const auto& x) { return x[1] > 0.0; })) released = true;
  }
  // The elastic column bounces off: after ~2L/c no node touches the plane and it moves away.
  EXPECT_TRUE(released);
  EXPECT_GT(momentum(s)[1], 0.0);
  // Energy: the wall removes normal kinetic energy only when it stops a node arriving at it (an
  // inelastic impact of the lumped contact layer, mass 1/40 of the column here: about 2.5 % of the
  // normal kinetic energy 22 J), and never adds any beyond the integrator's O((omega dt)^2) error.
  const double E = kinetic(s) + s.strain_energy();
  std::printf("wall: E0 %.6e J, E_end %.6e J (%.2f %% lost), %ld node projections\n", E0, E, 100 * (E0 - E) / E0,
              s.wall_projections());
  EXPECT_GT(s.wall_projections(), 0);
  EXPECT_LT(E, E0 * (1 + 1e-3));
  EXPECT_GT(E, 0.95 * E0);
}

TEST(FemBoundary, BilateralWallHoldsTheBaseFaceOnThePlane)
{
  const SingleThread one_thread;
  // boundary.wall_contact = "bilateral" (the wall model of the CalculiX Taylor-bar study): the same
  // column as RigidWallImpactAndRebound, whose base would leave the plane after ~2L/c, stays with
  // its base face on y = 0 (exactly: projected every step) while sliding free; tangential momentum
  // is conserved as before (the wall acts on normal components only).
  const Scene scene = wall_column_scene("bilateral");
  const NodeSet<3> nodes = build_node_set<3>(scene);
  fem::ExplicitSolid<3, materials::NeoHookean> s(scene, nodes,
                                                  materials::NeoHookean(scene.material.shear_modulus,
                                                                        scene.material.bulk_modulus));
  const double dt = s.time_step();
  s.internal_forces(false);
  s.accelerations();
  const Eigen::Vector3d p0 = momentum(s);
  const long n_steps = static_cast<long>(std::ceil(scene.time.end / dt));
  double max_top = 0.0;
  for (long k = 1; k <= n_steps; ++k) {
    s.step(dt);
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (nodes.has(i, NodeTag::base)) {
        ASSERT_EQ(s.x[i][1], 0.0) << "base node " << i << " off the wall, step " << k;
      }
      ASSERT_GE(s.x[i][1], 0.0) << "node " << i << " behind the wall at step " << k;
    }
    const Eigen::Vector3d p = momentum(s);
    ASSERT_NEAR(p[0], p0[0], 1e-12 * p0.norm());
    ASSERT_NEAR(p[2], p0[2], 1e-12 * p0.norm());
    for (const auto& x : s.x) max_top = std::max(max_top, x[1]);
  }
  // Held at its base, the column cannot fly off: it rings as a standing wave whose largest
  // extension strain is v/c ~ 1/44 (c = 2L / 0.045 s ~ 44 m/s, v = 1 m/s), so its top stays below
  // 1 + 2 v/c = 1.045 m (a factor 2 for the lateral motion); released (unilateral) it would be at
  // 1 + v (T - 2L/c) ~ 1.15 m by T = 0.2 s.
  EXPECT_LT(max_top, 1.045);
  EXPECT_GT(max_top, 1.0);  // it does extend (the wall holds the base, not the body)
}

TEST(FemBoundary, GravityAcceleratesTheCentreOfMass)
{
  const SingleThread one_thread;
  // Free body: sum_a f_int = 0, so p(t) = p(0) + M g t exactly (to rounding, 1e-12 of M |g| t).
  const Scene scene = test_support::scene_from_toml(
      test_support::elastic_box_toml(2, 0.05), {"body.gravity=[0.0, -9.81, 0.0]", "initial.random_velocity=0.1"});
  const NodeSet<2> nodes = build_node_set<2>(scene);
  fem::ExplicitSolid<2, materials::NeoHookean> s(scene, nodes,
                                                  materials::NeoHookean(scene.material.shear_modulus,
                                                                        scene.material.bulk_modulus));
  double M = 0.0;
  for (double m : s.mass) M += m;
  const double dt = s.time_step();
  s.internal_forces(false);
  s.accelerations();
  const Eigen::Vector2d p0 = momentum(s);
  for (int k = 1; k <= 500; ++k) s.step(dt);
  const Eigen::Vector2d expected = p0 + M * 500 * dt * Eigen::Vector2d(0.0, -9.81);
  EXPECT_LE((momentum(s) - expected).norm(), 1e-12 * M * 9.81 * 500 * dt);
}

TEST(FemBoundary, FixedNodesStayFixed)
{
  const SingleThread one_thread;
  const Scene scene = test_support::scene_from_toml(
      test_support::elastic_box_toml(3, 0.1), {"initial.velocity=[1.0, 0.2, 0.0]", "boundary.fixed=[\"base\", \"top\"]",
                                               "body.gravity=[0.0, -9.81, 0.0]"});
  const NodeSet<3> nodes = build_node_set<3>(scene);
  fem::ExplicitSolid<3, materials::NeoHookean> s(scene, nodes,
                                                  materials::NeoHookean(scene.material.shear_modulus,
                                                                        scene.material.bulk_modulus));
  const double dt = s.time_step();
  s.internal_forces(false);
  s.accelerations();
  for (int k = 1; k <= 200; ++k) s.step(dt);
  std::size_t n_fixed = 0, n_moved = 0;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (nodes.has(i, NodeTag::base) || nodes.has(i, NodeTag::top)) {
      ++n_fixed;
      EXPECT_EQ(s.x[i], nodes.X[i]) << "node " << i;  // exact: zero velocity and acceleration
      EXPECT_EQ(s.v[i].norm(), 0.0);
    } else if ((s.x[i] - nodes.X[i]).norm() > 1e-3) {
      ++n_moved;
    }
  }
  EXPECT_GT(n_fixed, 0u);
  EXPECT_GT(n_moved, 0u);
}
