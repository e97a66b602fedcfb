// The TL-SPH solid's stable step from the current state (sph/stable_step.h, issue 13): the
// operator factor beta of the corrected gradient, and dt following the Lagrangian wave speed of
// a compressed state, c_L = c / stretch to the law's stress terms (materials/wave_speed.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "cases/node_set.h"
#include "common/test_scenes.h"
#include "materials/neo_hookean.h"
#include "sph/corrected_gradient.h"
#include "sph/kernels.h"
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

/// The neo-Hookean TL-SPH solid on the elastic box of test_scenes.h (spacing 0.05 m), `extra` TOML
/// appended; scene and node set kept alive beside the solver that refers to them.
struct BoxSolid {
  explicit BoxSolid(const std::string& extra = "")
      : scene(test_support::scene_from_toml(test_support::elastic_box_toml(3, 0.05, extra))),
        nodes(build_node_set<3>(scene)),
        solid(scene, nodes, materials::NeoHookean(scene.material.shear_modulus, scene.material.bulk_modulus))
  {
  }
  Scene scene;
  NodeSet<3> nodes;
  sph::TotalLagrangianSolid<3, materials::NeoHookean> solid;
};

}  // namespace

TEST(SphStableStep, CompressedStateScalesTheStepByTheStretch)
{
  // A box under the homogeneous F = diag(1, s, 1) (Eq. 16 is exact for affine motions): every
  // particle has c_L^2 = M(s) / (rho0 s^2), so dt(s) / dt(1) = s sqrt(M(1) / M(s)) with M by hand.
  BoxSolid box;
  const Scene& scene = box.scene;
  const NodeSet<3>& nodes = box.nodes;
  auto& solid = box.solid;
  solid.deformation_and_stress(false);
  const double dt1 = solid.current_stable_dt();
  // Hand value at F = I: alpha beta h0 / c, c = sqrt((K + 4/3 mu) / rho0).
  const double c = std::sqrt((scene.material.bulk_modulus + 4.0 / 3.0 * scene.material.shear_modulus) /
                             scene.material.density);
  // The per-particle operator weights (sph/stable_step.h) scale the speed of the stiffest row.
  const auto& w = solid.operator_weights();
  const double w_max = *std::max_element(w.begin(), w.end());
  EXPECT_NEAR(dt1,
              solid.courant() * solid.step_factor() * scene.sph.smoothing_ratio * nodes.mean_edge_length /
                  (c * std::sqrt(w_max)),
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

TEST(SphStableStep, OperatorWeightsAreOneInTheBulk)
{
  // A 0.6 m cube at 0.05 m (13^3 particles, h / dx = 1.3): the centre particle and every
  // neighbour c of its row have full supports (6 dx from each face; the row of c reaches 2.6 dx),
  // so its Gershgorin row bound is the lattice's: w = 1 to the single-precision rounding of the
  // stored kernel factors (6e-8 relative, corrected_gradient.h).
  std::string toml = test_support::elastic_box_toml(3, 0.05);
  toml.replace(toml.find("size = [0.2, 1.0, 0.2]"), 22, "size = [0.6, 0.6, 0.6]");
  const Scene scene = test_support::scene_from_toml(toml);
  const NodeSet<3> nodes = build_node_set<3>(scene);
  ASSERT_EQ(nodes.size(), 13u * 13u * 13u);
  const materials::NeoHookean law(scene.material.shear_modulus, scene.material.bulk_modulus);
  const sph::TotalLagrangianSolid<3, materials::NeoHookean> solid(scene, nodes, law);
  const auto& w = solid.operator_weights();
  Eigen::Vector3d lo = nodes.X[0];
  for (const auto& X : nodes.X) lo = lo.cwiseMin(X);
  std::size_t centre = 0;
  for (std::size_t a = 0; a < nodes.size(); ++a)
    if ((nodes.X[a] - lo - Eigen::Vector3d::Constant(0.3)).norm() < 1e-9) centre = a;
  EXPECT_NEAR(w[centre], 1.0, 1e-6);
  EXPECT_GT(*std::max_element(w.begin(), w.end()), 1.2);  // truncated supports: stiffer rows
}

TEST(SphStableStep, OperatorWeightsBoundTheScalarOperatorsLargestEigenvalue)
{
  // Gershgorin (the theorem the weights rest on, sph/stable_step.h): the largest eigenvalue of the
  // scalar operator H = V^-1 G^T V G, G the corrected-gradient operator of the reference rows
  // ((G u)_c = sum_b u_b g_b(X_c), self term included), is at most max_a R_a = R_bulk max_a w_a.
  // H built densely for a 7^3 cube (0.3 m at 0.05 m) and solved by Eigen, independently of the
  // weights' row pass; R_bulk = (rho_lattice h / (dx ratio))^2 from the lattice row.
  std::string toml = test_support::elastic_box_toml(3, 0.05);
  toml.replace(toml.find("size = [0.2, 1.0, 0.2]"), 22, "size = [0.3, 0.3, 0.3]");
  const Scene scene = test_support::scene_from_toml(toml);
  const NodeSet<3> nodes = build_node_set<3>(scene);
  const std::size_t n = nodes.size();
  ASSERT_EQ(n, 343u);
  const materials::NeoHookean law(scene.material.shear_modulus, scene.material.bulk_modulus);
  const sph::TotalLagrangianSolid<3, materials::NeoHookean> solid(scene, nodes, law);
  const double ratio = scene.sph.smoothing_ratio, h = ratio * nodes.mean_edge_length;
  const sph::Kernel<3> kernel(sph::KernelType::wendland_c2, h);
  const auto grad = sph::compute_reference_gradients<3>(nodes.X, nodes.volume, kernel, true);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(3 * n, n);  // rows 3c..3c+2: g_b(X_c) in column b
  for (std::size_t c = 0; c < n; ++c)
    for (std::int64_t k = grad.rows.offset[c]; k < grad.rows.offset[c + 1]; ++k)
      G.block<3, 1>(3 * c, grad.rows.index[k]) = grad.gradient(c, k, nodes.X);
  Eigen::VectorXd V(n), V3(3 * n);
  for (std::size_t a = 0; a < n; ++a) V[a] = nodes.volume[a];
  for (std::size_t a = 0; a < 3 * n; ++a) V3[a] = nodes.volume[a / 3];
  // Symmetric form V^-1/2 (G^T V G) V^-1/2: the same eigenvalues as H.
  const Eigen::MatrixXd K = G.transpose() * V3.asDiagonal() * G;
  const Eigen::VectorXd s = V.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd S = s.asDiagonal() * K * s.asDiagonal();
  const double lambda = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
  const double rho_bulk = sph::lattice_row_norm<3>(sph::KernelType::wendland_c2, ratio) * ratio / h;
  const auto& w = solid.operator_weights();
  const double bound = rho_bulk * rho_bulk * *std::max_element(w.begin(), w.end());
  EXPECT_LE(lambda, bound * (1.0 + 1e-9));
  // The rule's own estimate, the bulk dispersion limit (2 / (beta h0))^2 times max_a w_a (the
  // normalised bound), is not a bound for a finite body (measured: 0.91 of this cube's lambda_max,
  // so alpha = 1 would run it at omega dt = 2.09); the default alpha must keep omega dt < 2 here:
  // omega dt = 2 alpha sqrt(lambda / rule) (1.67 measured).
  const double rule = std::pow(2.0 / (solid.step_factor() * h), 2) * *std::max_element(w.begin(), w.end());
  EXPECT_LT(2.0 * sph::kSphCourant * std::sqrt(lambda / rule), 2.0);
  std::cout << "[ info     ] lambda_max " << lambda << ", Gershgorin bound " << bound << " (ratio " << bound / lambda
            << "), the rule's estimate " << rule << " (ratio " << rule / lambda << ")\n";
}

// The strain-increment bound of the step (sph/stable_step.h, "strain increment"): an accuracy
// bound, dt <= epsilon / (the rate of ln lambda_min), beside the stability one.
TEST(SphStableStep, StrainIncrementBoundsTheNextStepByTheMeasuredRate)
{
  // A free box given the homogeneous compression rate v = -D y e_y from F = I. At F = I the stress
  // and so the accelerations vanish, so the first step is exactly affine: F^1 = diag(1, l, 1),
  // l = 1 - D dt, and the bound of lambda_min^-2 is exact for it (axisymmetric). The next step must
  // then be epsilon dt / |Delta ln lambda| with |Delta ln lambda| in the solver's form
  // tanh(-ln l) = (l^-2 - 1) / (l^-2 + 1): by hand, not from the solver.
  BoxSolid box;
  const NodeSet<3>& nodes = box.nodes;
  auto& solid = box.solid;
  solid.deformation_and_stress(false);
  solid.accelerations();
  const double dt = solid.current_stable_dt();  // the stability bound at F = I (no step measured yet)
  const double rate = 2.0 * sph::kSphStrainIncrement / dt;  // twice what the bound allows at this dt
  for (std::size_t a = 0; a < nodes.size(); ++a) solid.v[a] = Eigen::Vector3d(0.0, -rate * nodes.X[a][1], 0.0);
  solid.step(dt);
  const double l = 1.0 - rate * dt, s2 = 1.0 / (l * l);
  const double increment = (s2 - 1.0) / (s2 + 1.0);
  // 1e-9: F is exact to ~1e-13 per entry, increment ~0.02 (rounding of a difference of O(1) values).
  EXPECT_NEAR(solid.current_stable_dt(), sph::kSphStrainIncrement * dt / increment, 1e-9 * dt);
  // The bound is the rate's: epsilon / D to first order in D dt (here within 2 %, the tanh and the
  // finite increment), whatever dt measured it.
  EXPECT_NEAR(solid.current_stable_dt() * rate / sph::kSphStrainIncrement, 1.0, 0.02);
}

TEST(SphStableStep, WallContactBoundsTheStepBeforeTheImpact)
{
  // A box at gap g above a rigid wall approaching it at u: no deformation yet (F = I everywhere),
  // so the state rule gives the undeformed body's step, while the wall will stop the bottom layer
  // within any step longer than g / u. The first step must be at most (g + epsilon dx) / u (the
  // compression the stop imposes on the layer is then at most epsilon), and the bound must not act
  // on a box moving away.
  const double dx = 0.05, g = 0.2 * dx, u = 50.0;
  for (const double sign : {1.0, -1.0}) {
    BoxSolid box("[boundary]\nwall = true\nwall_point = [0.0, " + std::to_string(-g) +
                 ", 0.0]\nwall_normal = [0.0, 1.0, 0.0]\n");
    const NodeSet<3>& nodes = box.nodes;
    auto& solid = box.solid;
    double y_min = 1e30;
    for (const auto& X : nodes.X) y_min = std::min(y_min, X[1]);
    ASSERT_NEAR(y_min, 0.0, 1e-12);  // the box's base on y = 0: the gap is g
    ASSERT_NEAR(nodes.mean_edge_length, dx, 1e-12);  // the contact's length epsilon dx (BoxSolid's spacing)
    const double free_dt = solid.current_stable_dt();
    ASSERT_GT(free_dt, (g + sph::kSphStrainIncrement * dx) / u);  // else the test would not test the bound
    for (auto& v : solid.v) v = Eigen::Vector3d(0.0, -sign * u, 0.0);
    // A step short enough to change nothing else (a rigid translation by u tau: F = I to rounding,
    // accelerations 0), after which the step measures the state it reached: the bottom layer at
    // gap g - sign u tau.
    const double tau = 1e-9 * g / u;
    solid.deformation_and_stress(false);
    solid.accelerations();
    solid.step(tau);
    if (sign > 0.0)  // 1e-9: the gap is known to rounding of the positions (1e-16 m against 1e-3 m)
      EXPECT_NEAR(solid.current_stable_dt(), (g - u * tau + sph::kSphStrainIncrement * nodes.mean_edge_length) / u,
                  1e-9 * free_dt);
    else
      EXPECT_NEAR(solid.current_stable_dt(), free_dt, 1e-9 * free_dt);
  }
}
