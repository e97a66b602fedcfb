// NeoHookean::evaluate_lanes, the SIMD path of both solid solvers (the FE element's Gauss points,
// blocks of TL-SPH particles), against the law's scalar evaluate() and against the closed form.
// The lanes run evaluate()'s arithmetic; the vector code contracts products into FMAs where the
// scalar code does not always, so the two agree to a few ulp, not bit for bit. What must be exact
// is that a lane's result depends only on its own F (not on its lane or on the other lanes): the
// MPI identity tests compare runs whose ranks put a particle in different blocks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include <Eigen/Dense>

#include "materials/neo_hookean.h"
#include "materials/wave_speed.h"

using namespace sphfem::materials;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

namespace {

/// A random F (det F > 0) of the range the solids run through: stretches 0.05-2, rotation, shear.
Mat3 random_state(std::mt19937_64& rng)
{
  std::uniform_real_distribution<double> stretch(0.05, 2.0), entry(-0.3, 0.3);
  const Eigen::Quaterniond q(Eigen::Vector4d::NullaryExpr([&](Eigen::Index) { return entry(rng); }) +
                             Eigen::Vector4d(0, 0, 0, 1));
  Mat3 G;
  do {  // drawn again until det F > 0 (a small stretch with a large shear can invert)
    G = Mat3::NullaryExpr([&](Eigen::Index, Eigen::Index) { return entry(rng); });
    G.diagonal() = Vec3(stretch(rng), stretch(rng), stretch(rng));
  } while (!(G.determinant() > 0.0));
  return q.normalized().toRotationMatrix() * G;
}

constexpr int N = 8;
struct Block {
  alignas(64) double F[3][3][N], P[3][3][N], wave[N], energy[N], stretch2[N];
  void set(int l, const Mat3& Fl)
  {
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) F[i][k][l] = Fl(i, k);
  }
};

}  // namespace

TEST(NeoHookeanLanes, EveryLaneIsTheScalarEvaluateToRounding)
{
  // The Taylor bar's copper constants as a neo-Hookean solid; 512 states, plus F = I and an
  // inverted lane (det F < 0: NaN stress and energy, zero wave modulus in both paths).
  // Tolerances: a few ulp (2^-52 = 2.2e-16) of |P| and of M_tau from the different contraction of
  // the same sums (measured 6.6e-16 and 4.3e-16); the energy sums terms of both signs, so its
  // rounding is relative to its largest term, about mu + kappa (measured 2.5e-15 of |W|).
  const NeoHookean law(43.3e9, 130.0e9);
  const double scale = law.shear_modulus() + law.bulk_modulus();
  std::mt19937_64 rng(20261225);
  for (int block = 0; block < 64; ++block) {
    Block b;
    Mat3 Fs[N];
    for (int l = 0; l < N; ++l) {
      Fs[l] = block == 0 ? Mat3::Identity() : random_state(rng);
      if (block == 1 && l == 3) Fs[l].col(0) *= -1.0;  // inverted
      b.set(l, Fs[l]);
    }
    law.evaluate_lanes<N>(b.F, b.P, b.wave, b.energy, b.stretch2);
    for (int l = 0; l < N; ++l) {
      NeoHookean::History h;
      // The stable step's lambda_min^-2 from the lanes' cofactors (+inf for det F <= 0).
      const double s2 = inverse_stretch_squared_bound(Fs[l]);
      if (std::isinf(s2))
        EXPECT_TRUE(std::isinf(b.stretch2[l])) << "block " << block << " lane " << l;
      else
        EXPECT_LE(std::abs(b.stretch2[l] - s2), 4e-15 * s2) << "block " << block << " lane " << l;
      const StressResponse r = law.evaluate(Fs[l], h, h);
      if (block == 1 && l == 3) {
        EXPECT_TRUE(std::isnan(b.P[0][0][l]) && std::isnan(r.P(0, 0)));
        EXPECT_TRUE(std::isnan(b.energy[l]) && std::isnan(r.energy_density));
        EXPECT_EQ(b.wave[l], 0.0);
        EXPECT_EQ(r.wave_modulus, 0.0);
        continue;
      }
      Mat3 P;
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) P(i, k) = b.P[i][k][l];
      EXPECT_LE((P - r.P).norm(), 4e-15 * r.P.norm() + 1e-30) << "block " << block << " lane " << l;
      EXPECT_LE(std::abs(b.wave[l] - r.wave_modulus), 4e-15 * r.wave_modulus) << "block " << block << " lane " << l;
      EXPECT_LE(std::abs(b.energy[l] - r.energy_density), 1e-14 * scale) << "block " << block << " lane " << l;
    }
  }
}

TEST(NeoHookeanLanes, ALanesResultIsBitwiseIndependentOfItsLaneAndOfTheOthers)
{
  // One state in every lane of blocks whose other lanes hold different states: the same bits.
  const NeoHookean law(0.3571e6, 1.67e6);
  std::mt19937_64 rng(7);
  const Mat3 target = random_state(rng);
  Block ref;
  for (int l = 0; l < N; ++l) ref.set(l, random_state(rng));
  ref.set(0, target);
  law.evaluate_lanes<N>(ref.F, ref.P, ref.wave, ref.energy);
  for (int lane = 0; lane < N; ++lane) {
    Block b;
    for (int l = 0; l < N; ++l) b.set(l, l == lane ? target : random_state(rng));
    law.evaluate_lanes<N>(b.F, b.P, b.wave, b.energy);
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) EXPECT_TRUE(same_bits(b.P[i][k][lane], ref.P[i][k][0])) << "lane " << lane;
    EXPECT_TRUE(same_bits(b.wave[lane], ref.wave[0])) << "lane " << lane;
    EXPECT_TRUE(same_bits(b.energy[lane], ref.energy[0])) << "lane " << lane;
  }
}

TEST(NeoHookeanLanes, StressIsTheClosedFormOfTheBanner)
{
  // P = mu J^-2/3 (F - I1/3 F^-T) + kappa/2 (J^2 - 1) F^-T with Eigen's inverse and std::cbrt:
  // the lanes' cofactor form and fast cube root agree to rounding (1e-13 of |P|), and P(I) = 0.
  const NeoHookean law(0.3571e6, 1.67e6);
  const double mu = law.shear_modulus(), kappa = law.bulk_modulus();
  alignas(64) double F[3][3][2], P[3][3][2], wave[2];
  Mat3 Fs[2];
  Fs[0] = Mat3::Identity();
  Fs[1] << 1.1, 0.2, -0.05, 0.03, 0.8, 0.1, -0.02, 0.04, 1.3;
  for (int l = 0; l < 2; ++l)
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) F[i][k][l] = Fs[l](i, k);
  law.evaluate_lanes<2>(F, P, wave, nullptr);
  for (int l = 0; l < 2; ++l) {
    const double J = Fs[l].determinant();
    const Mat3 FinvT = Fs[l].inverse().transpose();
    const Mat3 expected = mu * std::pow(J, -2.0 / 3.0) * (Fs[l] - Fs[l].squaredNorm() / 3.0 * FinvT) +
                          0.5 * kappa * (J * J - 1.0) * FinvT;
    Mat3 got;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) got(i, k) = P[i][k][l];
    EXPECT_LE((got - expected).norm(), 1e-13 * std::max(1.0, expected.norm())) << "lane " << l;
  }
  EXPECT_DOUBLE_EQ(wave[0], kappa + 4.0 / 3.0 * mu);  // K + 4/3 mu at F = I (materials/wave_speed.h)
}
