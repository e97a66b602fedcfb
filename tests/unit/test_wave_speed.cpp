// The wave-speed bounds of the stable-step rules (materials/wave_speed.h, issue 13): against the
// acoustic tensor Q_ik(N) = A_iJkL N_J N_L of the first elasticity tensor A = dP/dF computed here by
// central finite differences of the laws' P, maximised over directions N, and against hand values.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Dense>

#include "cases/run_loop.h"
#include "materials/j2_simo1992.h"
#include "materials/neo_hookean.h"
#include "materials/solid_material.h"
#include "materials/wave_speed.h"

using namespace sphfem::materials;

namespace {

/// rho0 c_L^2 of the state: the largest eigenvalue of Q(N) over unit N (a Fibonacci sphere of
/// 4000 directions plus the coordinate axes), Q by central differences of P(F) (step 1e-6 |F|:
/// relative error ~1e-9 for these smooth laws).
template <class PofF>
double acoustic_modulus(const PofF& P, const Mat3& F, Vec3* best_dir = nullptr)
{
  Eigen::Matrix<double, 9, 9> A;  // A(iJ, kL)
  const double eps = 1e-6 * F.norm();
  for (int k = 0; k < 3; ++k)
    for (int L = 0; L < 3; ++L) {
      Mat3 Fp = F, Fm = F;
      Fp(k, L) += eps;
      Fm(k, L) -= eps;
      const Mat3 dP = (P(Fp) - P(Fm)) / (2.0 * eps);
      for (int i = 0; i < 3; ++i)
        for (int J = 0; J < 3; ++J) A(3 * i + J, 3 * k + L) = dP(i, J);
    }
  auto q_max = [&](const Vec3& N) {
    Mat3 Q = Mat3::Zero();
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k)
        for (int J = 0; J < 3; ++J)
          for (int L = 0; L < 3; ++L) Q(i, k) += A(3 * i + J, 3 * k + L) * N[J] * N[L];
    return Eigen::SelfAdjointEigenSolver<Mat3>(0.5 * (Q + Q.transpose()), Eigen::EigenvaluesOnly).eigenvalues()(2);
  };
  double best = 0.0;
  const int n = 4000;
  const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
  auto consider = [&](const Vec3& N) {
    const double v = q_max(N);
    if (v > best) {
      best = v;
      if (best_dir) *best_dir = N;
    }
  };
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1.0 - z * z);
    consider(Vec3(r * std::cos(golden * i), r * std::sin(golden * i), z));
  }
  for (int d = 0; d < 3; ++d) consider(Vec3::Unit(d));
  return best;
}

Mat3 uniaxial(double stretch, double lateral)
{
  return Vec3(lateral, stretch, lateral).asDiagonal();  // axis y, the Taylor bar's
}

}  // namespace

TEST(WaveSpeed, ReferenceStateGivesThePWaveModulusOfEq13)
{
  // Hand value: at F = I the bound is K + 4/3 mu exactly (wave_speed.h), and so is the acoustic
  // tensor's largest eigenvalue (the longitudinal wave of linear elasticity).
  const NeoHookean nh(0.3571e6, 1.67e6);
  const double M = 1.67e6 + 4.0 / 3.0 * 0.3571e6;
  EXPECT_NEAR(lagrangian_wave_modulus(Mat3::Identity(), nh.wave_modulus(Mat3::Identity(), {})), M, 1e-12 * M);
  EXPECT_NEAR(acoustic_modulus([&](const Mat3& F) { return nh.first_piola_kirchhoff(F); }, Mat3::Identity()), M,
              1e-7 * M);
  const SolidMaterial cu = J2Plasticity(117e9, 0.35, 0.4e9, 0.1e9);
  const double M_cu = 117e9 * 0.65 / (1.35 * 0.3);  // E (1 - nu) / ((1 + nu)(1 - 2 nu))
  EXPECT_NEAR(lagrangian_wave_speed(cu, Mat3::Identity(), 8930.0), std::sqrt(M_cu / 8930.0), 1e-12 * 4586.0);
}

TEST(WaveSpeed, NeoHookeanUniaxialCompressionBoundsTheFiniteDifferenceAcousticTensor)
{
  // The oscillating cylinder's rubber (kappa / mu = 4.7) under uniaxial compression, laterally free
  // (isochoric, J = 1) and laterally held (J = stretch), down to stretch 0.3.
  const double mu = 0.3571e6, kappa = 1.67e6;
  const NeoHookean nh(mu, kappa);
  for (double l : {0.9, 0.6, 0.3}) {
    for (bool held : {false, true}) {
      const Mat3 F = uniaxial(l, held ? 1.0 : 1.0 / std::sqrt(l));
      Vec3 dir;
      const double exact = acoustic_modulus([&](const Mat3& G) { return nh.first_piola_kirchhoff(G); }, F, &dir);
      const double bound = lagrangian_wave_modulus(F, nh.wave_modulus(F, {}));
      // A bound: never below the largest eigenvalue (FD error 1e-7 relative).
      EXPECT_GE(bound, exact * (1.0 - 1e-7)) << "stretch " << l << (held ? " held" : " free");
      // The fastest wave runs along the compressed axis, at about c / stretch (wave_speed.h).
      EXPECT_GT(std::abs(dir[1]), 0.999) << "stretch " << l;
      // Tight to the derivation: along the axis n = e_y / l and the exact longitudinal value is
      // (kappa + 4/3 mu_bar - s_yy / 3 + p) / l^2 (the tangent of wave_speed.h contracted by hand), so
      // the bound exceeds it by ((4/3 + sqrt(2/3)) |s|_F + s_yy / 3) / l^2 and no more.
      const double J = F.determinant(), Jm23 = std::pow(J, -2.0 / 3.0);
      const Mat3 b = F * F.transpose();
      const Mat3 s = mu * Jm23 * (b - b.trace() / 3.0 * Mat3::Identity());
      const double mu_bar = mu * Jm23 * b.trace() / 3.0, p = 0.5 * kappa * (J * J - 1.0);
      const double longitudinal = (kappa + 4.0 / 3.0 * mu_bar - s(1, 1) / 3.0 + p) / (l * l);
      EXPECT_NEAR(exact, longitudinal, 1e-6 * exact) << "stretch " << l;
      EXPECT_NEAR(bound - longitudinal, (kDeviatorWaveFactor * s.norm() + s(1, 1) / 3.0) / (l * l), 1e-9 * bound);
    }
  }
}

TEST(WaveSpeed, RotatedAndShearedStatesStayBounded)
{
  // General states (rotation, shear, triaxial stretch): the bound holds whatever the direction.
  const NeoHookean nh(0.3571e6, 1.67e6);
  const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  Mat3 S;
  S << 1.0, 0.6, 0.0, 0.0, 0.8, 0.2, 0.1, 0.0, 1.3;
  for (const Mat3& F : {Mat3(R * S), Mat3(S * R), Mat3(R * uniaxial(0.4, 1.2))}) {
    const double exact = acoustic_modulus([&](const Mat3& G) { return nh.first_piola_kirchhoff(G); }, F);
    EXPECT_GE(lagrangian_wave_modulus(F, nh.wave_modulus(F, {})), exact * (1.0 - 1e-7));
  }
}

TEST(WaveSpeed, InverseStretchBoundIsExactForAxisymmetricStatesAndBoundsOthers)
{
  // lambda_max(C^-1) = 1 / lambda_min^2: exact when the two larger stretches are equal (the
  // Wolkowicz-Styan bound is attained), an upper bound otherwise, rotation invariant.
  const Mat3 R = Eigen::AngleAxisd(1.1, Vec3(-1, 2, 0.5).normalized()).toRotationMatrix();
  EXPECT_NEAR(inverse_stretch_squared_bound(Mat3(R * uniaxial(0.05, 4.0))), 400.0, 1e-9 * 400.0);
  EXPECT_NEAR(inverse_stretch_squared_bound(Mat3::Identity()), 1.0, 1e-15);
  const Mat3 F = R * Mat3(Vec3(0.5, 2.0, 1.0).asDiagonal());
  const double exact = 1.0 / std::pow(sphfem::smallest_stretch(F), 2);  // 4
  EXPECT_GE(inverse_stretch_squared_bound(F), exact);
  // m + sqrt(2) s with eigenvalues (4, 1/4, 1) of C^-1: m = 1.75, s^2 = (16 + 1/16 + 1)/3 - m^2.
  const double m = 1.75, s = std::sqrt((16.0 + 1.0 / 16.0 + 1.0) / 3.0 - m * m);
  EXPECT_NEAR(inverse_stretch_squared_bound(F), m + std::sqrt(2.0) * s, 1e-12);
  EXPECT_EQ(inverse_stretch_squared_bound(Mat3(Vec3(1.0, -1.0, 1.0).asDiagonal())),
            std::numeric_limits<double>::infinity());  // det F < 0
}

TEST(WaveSpeed, PlasticallyCompressedCopperGivesTheSpeedOverTheStretch)
{
  // Copper of the Taylor bar flowing plastically in isochoric uniaxial compression to stretch l
  // (the impact face's axis reaches l ~ 0.03): c_L = c / l to the stress terms of the bound,
  // (4/3 mu_bar - 4/3 mu + 2.15 |s|) / M0 <= 2.15 sqrt(2/3) sigma_y / M0 + O((sigma_y/mu)^2) = 0.4 %.
  const J2Plasticity cu(117e9, 0.35, 0.4e9, 0.1e9);
  const double M0 = cu.p_wave_modulus();
  for (double l : {0.5, 0.1, 0.03}) {
    J2Plasticity::History h, next;
    const int n = 200;  // load in increments, as an explicit run does
    for (int k = 1; k <= n; ++k) {
      const double lk = std::pow(l, static_cast<double>(k) / n);
      cu.evaluate(uniaxial(lk, 1.0 / std::sqrt(lk)), h, next);
      h = next;
    }
    ASSERT_GT(h.equivalent_plastic_strain, 0.9 * -std::log(l));  // flowing (elastic part ~sigma_y / E)
    const Mat3 F = uniaxial(l, 1.0 / std::sqrt(l));
    const double c_ratio = std::sqrt(lagrangian_wave_modulus(F, cu.wave_modulus(F, h)) / M0);
    EXPECT_NEAR(c_ratio * l, 1.0, 0.004 + 1e-3) << "stretch " << l;  // + the elastic strain's share
    // ... and it bounds the acoustic tensor of the law's algorithmic response (P at F from the
    // committed history: the map the explicit step sees).
    const double exact = acoustic_modulus(
        [&](const Mat3& G) {
          J2Plasticity::History tmp;
          return cu.evaluate(G, h, tmp).P;
        },
        F);
    EXPECT_GE(lagrangian_wave_modulus(F, cu.wave_modulus(F, h)), exact * (1.0 - 1e-6)) << "stretch " << l;
  }
}
