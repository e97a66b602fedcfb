// NeoHookean and J2Plasticity::evaluate_lanes, the SIMD path of both solid solvers (the FE
// element's Gauss points, blocks of TL-SPH particles), against the laws' scalar evaluate() and
// against the closed form.
// The lanes run evaluate()'s arithmetic; the vector code contracts products into FMAs where the
// scalar code does not always, so the two agree to a few ulp, not bit for bit. What must be exact
// is that a lane's result depends only on its own F and history (not on its lane or on the other
// lanes): the MPI identity tests compare runs whose ranks put a particle in different blocks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include <Eigen/Dense>

#include "materials/j2_simo1992.h"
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

namespace {

using History = J2Plasticity::History;

/// The Taylor bar's copper (Bonet et al. 2004, Table 1).
J2Plasticity copper() { return J2Plasticity(117e9, 0.35, 0.4e9, 0.1e9); }

/// A plastic history as the solvers make it: the law's own update along a straining path from
/// F = I to F_end (n steps), so C_p^{-1} is unimodular and symmetric and alpha > 0.
History strained_history(const J2Plasticity& law, const Mat3& F_end, int n)
{
  History h;
  for (int s = 1; s <= n; ++s) {
    const Mat3 Fs = Mat3::Identity() + (F_end - Mat3::Identity()) * (static_cast<double>(s) / n);
    law.evaluate(Fs, h, h);
  }
  return h;
}

/// A state near F0: entries perturbed by a fraction of a yield strain (~0.3 %) about the identity
/// (elastic) or about a large pre-strain on the yield surface (lanes split between loading and
/// unloading).
Mat3 near(const Mat3& F0, std::mt19937_64& rng, double amplitude)
{
  std::uniform_real_distribution<double> entry(-amplitude, amplitude);
  return F0 + Mat3::NullaryExpr([&](Eigen::Index, Eigen::Index) { return entry(rng); }) * F0;
}

struct J2Block {
  alignas(64) double F[3][3][N], P[3][3][N], wave[N], energy[N], dissipation[N], stretch2[N];
  History hist[N], updated[N];
  const History* old_p[N];
  History* updated_p[N];
  J2Block()
  {
    for (int l = 0; l < N; ++l) {
      old_p[l] = &hist[l];
      updated_p[l] = &updated[l];
    }
  }
  void set(int l, const Mat3& Fl, const History& h)
  {
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) F[i][k][l] = Fl(i, k);
    hist[l] = h;
  }
  void run(const J2Plasticity& law)
  {
    law.evaluate_lanes<N>(F, old_p, updated_p, P, wave, energy, dissipation, stretch2);
  }
  Mat3 stress(int l) const
  {
    Mat3 Pl;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) Pl(i, k) = P[i][k][l];
    return Pl;
  }
};

}  // namespace

TEST(J2Lanes, EveryLaneIsTheScalarEvaluateToRoundingLoadingUnloadingAndFailed)
{
  // 64 blocks of 8 states: virgin and plastically pre-strained histories (up to 60 % axial
  // compression, the Taylor bar's impact face), F near them so that some lanes yield and some
  // unload; one inverted lane. Every lane: stress, M_tau, lambda_min^-2, energy, dissipation and
  // the updated history against evaluate() on the same point.
  // Tolerances: both paths run the same arithmetic (trial, return_start, shift_step,
  // return_finish), contracted into FMAs differently (the lanes' vector loops; evaluate() inlined
  // here), so they differ by rounding. The trial b - I = H + H^T + H H^T + F G F^T sums terms of
  // size |F|^2 (1 + |G|) that cancel to the elastic strain (~1e-2), so the stress's rounding is a
  // few ulp of mu |F|^2 (1 + |G|) (measured at most 1.4e-17 of it with the return still per point;
  // bound 1e-15); M_tau likewise; the energy sums terms of both signs of size
  // (mu + kappa) |F|^2 (1 + |G|). The updated history's G and alpha: a few ulp of their size.
  const J2Plasticity law = copper();
  const double scale = law.shear_modulus() + law.bulk_modulus();
  std::mt19937_64 rng(20261225);
  std::uniform_real_distribution<double> compression(0.4, 1.0), shear(-0.3, 0.3);
  int yielding = 0, elastic = 0;
  for (int block = 0; block < 64; ++block) {
    J2Block b;
    Mat3 Fs[N];
    for (int l = 0; l < N; ++l) {
      Mat3 F0 = Mat3::Identity();
      History h;
      if (l % 2 == 1) {  // a plastic history from a finite compression with shear
        const double c = compression(rng);
        F0 << 1.0 / std::sqrt(c), shear(rng), 0.0, 0.0, c, 0.0, 0.0, 0.0, 1.0 / std::sqrt(c);
        h = strained_history(law, F0, 40);
      }
      Fs[l] = block == 0 ? Mat3::Identity() : near(F0, rng, 1e-3);
      if (block == 1 && l == 3) Fs[l].col(0) *= -1.0;  // inverted
      b.set(l, Fs[l], h);
    }
    b.run(law);
    for (int l = 0; l < N; ++l) {
      History h_scalar;
      const StressResponse r = law.evaluate(Fs[l], b.hist[l], h_scalar);
      if (block == 1 && l == 3) {
        EXPECT_TRUE(std::isnan(b.P[0][0][l]) && std::isnan(r.P(0, 0)));
        EXPECT_TRUE(std::isnan(b.energy[l]) && std::isnan(r.energy_density));
        EXPECT_EQ(b.wave[l], 0.0);
        EXPECT_TRUE(std::isinf(b.stretch2[l]));
        continue;
      }
      const bool yields = r.dissipation_density > 0.0;
      (yields ? yielding : elastic)++;
      const double terms = Fs[l].squaredNorm() * (1.0 + b.hist[l].inverse_plastic_metric_deviation.norm());
      const double mu = law.shear_modulus();
      EXPECT_LE((b.stress(l) - r.P).norm(), 1e-15 * mu * terms) << "block " << block << " lane " << l;
      EXPECT_LE(std::abs(b.wave[l] - r.wave_modulus), 1e-15 * mu * terms + 4e-15 * r.wave_modulus)
          << "block " << block << " lane " << l;
      EXPECT_LE(std::abs(b.energy[l] - r.energy_density), 1e-14 * scale * terms) << "block " << block << " lane " << l;
      // D = sigma_y dalpha: the rounding of dalpha (below) times the flow stress.
      EXPECT_LE(std::abs(b.dissipation[l] - r.dissipation_density), 1e-15 * law.flow_stress(1.0) * terms)
          << "block " << block << " lane " << l;
      // lambda_min^-2 = (m + sqrt(2 var)) / J^2 (wave_speed.h) with var = tr(S^2)/3 - m^2, S = J^2 C^-1:
      // var cancels to the squared strain near F = I (1e-6 for these lanes), so a few ulp of m^2 in
      // it move sqrt(2 var) by 1e-15 m^2 / sqrt(2 var), up to 1e-13 of the bound here.
      const double s2 = inverse_stretch_squared_bound(Fs[l]);
      const double J = Fs[l].determinant();
      const Mat3 S = J * J * (Fs[l].transpose() * Fs[l]).inverse();
      const double m = S.trace() / 3.0, var = std::max(0.0, (S * S).trace() / 3.0 - m * m);
      EXPECT_LE(std::abs(b.stretch2[l] - s2), 4e-15 * s2 + 1e-15 * m * m / (std::sqrt(2.0 * var) + 1e-300) / (J * J))
          << "block " << block << " lane " << l;
      const Mat3 dG = b.updated[l].inverse_plastic_metric_deviation - h_scalar.inverse_plastic_metric_deviation;
      EXPECT_LE(dG.norm(), 1e-15 * terms) << "block " << block << " lane " << l;
      EXPECT_LE(std::abs(b.updated[l].equivalent_plastic_strain - h_scalar.equivalent_plastic_strain),
                1e-15 * h_scalar.equivalent_plastic_strain)
          << "block " << block << " lane " << l;
    }
  }
  // Both branches were exercised (a test of the lanes that never yield would pass a lanes path
  // without the return).
  EXPECT_GT(yielding, 100);
  EXPECT_GT(elastic, 100);
}

TEST(J2Lanes, InPlaceUpdateAndALanesResultIsBitwiseIndependentOfItsLane)
{
  // One yielding and one unloading state in every lane of blocks whose other lanes differ, with
  // the history updated in place (updated = old, the solvers' committing pass): the same bits.
  const J2Plasticity law = copper();
  std::mt19937_64 rng(11);
  Mat3 F0;
  F0 << 1.2, 0.1, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 1.2;
  const History h0 = strained_history(law, F0, 40);
  const Mat3 loading = F0 + 1e-3 * (F0 - Mat3::Identity());  // further along the path: yields
  const Mat3 unloading = Mat3::Identity() + 0.999 * (F0 - Mat3::Identity());  // back along it: elastic
  for (const bool yields : {true, false}) {
    const Mat3& target = yields ? loading : unloading;
    J2Block ref;
    ref.set(0, target, h0);
    for (int l = 1; l < N; ++l) ref.set(l, near(F0, rng, 1e-3), h0);
    ref.run(law);
    EXPECT_EQ(ref.dissipation[0] > 0.0, yields);
    for (int lane = 0; lane < N; ++lane) {
      J2Block b;
      for (int l = 0; l < N; ++l) {
        b.set(l, l == lane ? target : near(F0, rng, 1e-3), h0);
        b.updated_p[l] = &b.hist[l];  // in place
      }
      b.run(law);
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) {
          EXPECT_TRUE(same_bits(b.P[i][k][lane], ref.P[i][k][0])) << "lane " << lane;
          EXPECT_TRUE(same_bits(b.hist[lane].inverse_plastic_metric_deviation(i, k),
                                ref.updated[0].inverse_plastic_metric_deviation(i, k)));
        }
      EXPECT_TRUE(same_bits(b.wave[lane], ref.wave[0])) << "lane " << lane;
      EXPECT_TRUE(same_bits(b.energy[lane], ref.energy[0])) << "lane " << lane;
      EXPECT_TRUE(same_bits(b.hist[lane].equivalent_plastic_strain, ref.updated[0].equivalent_plastic_strain));
    }
  }
}
