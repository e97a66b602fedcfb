// The momentum figure of a run (issue 15 item 6, io/solid_recorder.h): a body held by supports
// reports the support reaction impulse J = p(t) - p(0) - M g t, a free body its momentum drift.
//
// Supported: an elastic column (the oscillating cylinder's rubber, 2-D plane strain) fixed at its
// base and loaded by gravity from rest. Over [0, t] the support must carry the weight, J_y = M |g| t,
// up to the column's own momentum p_y(t), which oscillates about zero: the suddenly applied weight
// excites the axial modes with a velocity amplitude of at most g / omega_1 (static sag g / omega_1^2
// times omega_1), omega_1 = (pi / 2) sqrt(E / rho) / L the first axial mode of a fixed-free bar
// (E the 3-D Young's modulus: plane strain is stiffer, so the true omega_1 is higher and the bound
// holds). Hence |J_y - M |g| t| <= M g / omega_1, i.e. a relative error at most 1 / (omega_1 t).
// Free: the same column with nothing fixed and no gravity, moving sideways: no impulse reported, the
// drift is round-off (the pair forces of Eq. 17 are antisymmetric).
#include <gtest/gtest.h>

#include <cmath>

#include "common/test_scenes.h"
#include "sph/total_lagrangian.h"

using namespace sphfem;

TEST(SupportReaction, FixedColumnUnderGravityCarriesItsWeight)
{
  const double g = 9.81, t_end = 0.5, L = 1.0, rho = 1100.0;
  const Scene s = test_support::scene_from_toml(
      test_support::elastic_box_toml(2, 0.05, "[boundary]\nfixed = [\"base\"]\n[body]\ngravity = [0.0, -9.81, 0.0]\n"),
      {"time.end=0.5"});
  RunOptions opt;
  opt.out_dir = "support_reaction_fixed";
  opt.quiet = true;
  const nlohmann::json j = sph::run_sph_solid<2>(s, opt);
  ASSERT_EQ(j["status"], "completed");
  ASSERT_TRUE(j.contains("support_reaction_impulse_N_s"));
  EXPECT_EQ(j["supports"], "fixed nodes base");
  const double M = rho * 0.2 * L;  // per unit thickness (plane strain): the box is 0.2 x 1.0
  const double mu = s.material.shear_modulus, kappa = s.material.bulk_modulus;
  const double E = 9.0 * kappa * mu / (3.0 * kappa + mu);
  const double omega1 = 0.5 * M_PI * std::sqrt(E / rho) / L;
  const double Jy = j["support_reaction_impulse_N_s"][1].get<double>();
  std::printf("support reaction impulse J_y = %.6e N s, weight impulse M g t = %.6e N s, bound M g / omega_1 = %.3e\n",
              Jy, M * g * t_end, M * g / omega1);
  EXPECT_NEAR(Jy, M * g * t_end, M * g / omega1);
  EXPECT_NEAR(j["support_reaction_impulse_N_s"][0].get<double>(), 0.0, M * g / omega1);  // no sideways load
}

TEST(SupportReaction, FreeBodyReportsItsDriftAndNoImpulse)
{
  const Scene s = test_support::scene_from_toml(test_support::elastic_box_toml(2, 0.05, "[initial]\nvelocity = [1.0, 0.0, 0.0]\n"),
                                                {"time.end=0.1"});
  RunOptions opt;
  opt.out_dir = "support_reaction_free";
  opt.quiet = true;
  const nlohmann::json j = sph::run_sph_solid<2>(s, opt);
  ASSERT_EQ(j["status"], "completed");
  EXPECT_FALSE(j.contains("support_reaction_impulse_N_s"));
  EXPECT_LT(j["momentum_drift_rel"].get<double>(), 1e-12);  // round-off of antisymmetric pair forces
}
