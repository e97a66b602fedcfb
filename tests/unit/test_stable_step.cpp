// The TL-SPH solid's stable step from the current state (sph/stable_step.h, issue 13): the
// operator factor beta of the corrected gradient, and dt following the Lagrangian wave speed of
// a compressed state, c_L = c / stretch to the law's stress terms (materials/wave_speed.h).
#include <gtest/gtest.h>

#include <cmath>

#include "cases/node_set.h"
#include "common/test_scenes.h"
#include "materials/neo_hookean.h"
#include "sph/stable_step.h"
#include "sph/total_lagrangian.h"

using namespace sphfem;

TEST(SphStableStep, OperatorFactorResolvesTheDispersionMaximum)
{
  // 25 k-samples per axis (the run's) against 61 (the stability study's): the maximum of the
  // smooth |s(k)| is resolved to 0.5 %, always from below (a coarser scan cannot find a larger
  // maximum, so beta is never underestimated by more than that).
  for (double ratio : {1.0, 1.3}) {
    const double fine = sph::bulk_courant_limit<3>(sph::KernelType::wendland_c2, ratio, 61) / ratio;
    const double run = sph::operator_step_factor<3>(sph::KernelType::wendland_c2, ratio);
    EXPECT_GE(run, fine * (1.0 - 1e-12)) << ratio;
    EXPECT_LE(run, fine * 1.005) << ratio;
  }
  // Eq. (13) writes dt <= alpha h / c: the corrected operator's eigenvalue scale is 1 / h0, so beta
  // (in units of h0 / c) hardly moves with h / dx (within 5 % from 1.0 to 1.3), while in units of the
  // spacing it grows with h / dx.
  const double b10 = sph::operator_step_factor<3>(sph::KernelType::wendland_c2, 1.0);
  const double b13 = sph::operator_step_factor<3>(sph::KernelType::wendland_c2, 1.3);
  EXPECT_NEAR(b13 / b10, 1.0, 0.05);
  EXPECT_GT(1.3 * b13, 1.2 * b10);
}

namespace {

/// rho0 c^2 bound of the neo-Hookean at F = diag(1, s, 1) (laterally held compression along y),
/// written out by hand from the banner of materials/wave_speed.h: J = s, b = diag(1, s^2, 1),
/// mu_bar = mu J^-2/3 tr b / 3, |dev b|, p = kappa/2 (J^2 - 1).
double held_compression_modulus(double mu, double kappa, double s)
{
  const double Jm23 = std::pow(s, -2.0 / 3.0), trb = 2.0 + s * s, m = trb / 3.0;
  const double dev = std::sqrt(2.0 * (1.0 - m) * (1.0 - m) + (s * s - m) * (s * s - m));
  return kappa + 4.0 / 3.0 * mu * Jm23 * m + (4.0 / 3.0 + std::sqrt(2.0 / 3.0)) * mu * Jm23 * dev +
         0.5 * kappa * (s * s - 1.0);
}

}  // namespace

TEST(SphStableStep, CompressedStateScalesTheStepByTheStretch)
{
  // A box under the homogeneous F = diag(1, s, 1) (Eq. 16 is exact for affine motions): every
  // particle has c_L^2 = M(s) / (rho0 s^2), so dt(s) / dt(1) = s sqrt(M(1) / M(s)) with M by hand.
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(3, 0.05));
  const NodeSet<3> nodes = build_node_set<3>(scene);
  const materials::NeoHookean law(scene.material.shear_modulus, scene.material.bulk_modulus);
  sph::TotalLagrangianSolid<3, materials::NeoHookean> solid(scene, nodes, law);
  solid.deformation_and_stress(false);
  const double dt1 = solid.current_stable_dt();
  // Hand value at F = I: alpha beta h0 / c, c = sqrt((K + 4/3 mu) / rho0).
  const double c = std::sqrt((scene.material.bulk_modulus + 4.0 / 3.0 * scene.material.shear_modulus) /
                             scene.material.density);
  EXPECT_NEAR(dt1, solid.courant() * solid.step_factor() * scene.sph.smoothing_ratio * nodes.mean_edge_length / c,
              1e-12 * dt1);
  const double M1 = held_compression_modulus(scene.material.shear_modulus, scene.material.bulk_modulus, 1.0);
  for (double s : {0.8, 0.5, 0.2}) {
    Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
    F(1, 1) = s;
    for (std::size_t a = 0; a < nodes.size(); ++a) solid.x[a] = F * nodes.X[a];
    solid.deformation_and_stress(false);
    const double M = held_compression_modulus(scene.material.shear_modulus, scene.material.bulk_modulus, s);
    // 1e-9: F is exact to ~1e-13 at every particle; the ratio is then rounding.
    EXPECT_NEAR(solid.current_stable_dt() / dt1, s * std::sqrt(M1 / M), 1e-9) << "stretch " << s;
  }
}
