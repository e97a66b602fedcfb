// The variational structure's promises (Sec. 3, Eqs. 8-11): a free body conserves linear and
// angular momentum to round-off; a free elastic vibration conserves total energy (issue 2).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "common/test_scenes.h"
#include "sph/total_lagrangian.h"

using namespace sphfem;

// Momentum relative to sum_a m_a |v_a(0)| (io/solid_recorder.h). Each step adds round-off of
// order eps |T| dt per particle; over 2000 steps this stays far below 1e-12. Angular momentum is
// conserved exactly by the kick-drift-kick scheme for a rotation-invariant energy (P F^T symmetric).
TEST(TotalLagrangianConservation, FreeBodyConservesMomentum3D)
{
  const Scene scene = test_support::scene_from_toml(
      test_support::elastic_box_toml(3, 0.05),
      {"initial.random_velocity=0.5", "initial.angular_velocity=[0.3, -0.2, 1.5]", "initial.spin_centre=[0.1, 0.5, 0.1]",
       "initial.position_jitter=0.1", "time.end=10.0", "output.interval=0.01",
       // Courant 0.15 of the state-based rule (sph/stable_step.h: alpha beta h0 / c_L, beta h0 = 2.2
       // spacings here): about the step of the former rule at 0.3 (0.3 of the smallest jittered
       // cell edge). At 0.3 of the new rule the step is 2.8x larger and this jittered cloud
       // (jitter 0.1, off the lattice beta is derived for) closes its energy to 1.2 %, above the 1 %
       // asserted below (leap-frog's error grows as dt^2); the subject here is momentum, the energy
       // check guards stability. The default's accuracy on jittered clouds is an open item of issue 13.
       "time.courant=0.15"});
  RunOptions opt;
  opt.out_dir = "free_body_3d";
  opt.quiet = true;
  opt.max_steps = 2000;
  const auto j = sph::run_sph_solid<3>(scene, opt);
  ASSERT_EQ(j["n_steps"].get<long>(), 2000);
  EXPECT_LT(j["momentum_drift_rel"].get<double>(), 1e-12);
  EXPECT_LT(j["angular_momentum_drift_rel"].get<double>(), 1e-12);
  // Leap-frog keeps the energy error bounded for a stable step (symplectic): well under 1 %.
  EXPECT_LT(j["energy_error_rel"].get<double>(), 1e-2);
}

TEST(TotalLagrangianConservation, FreeBodyConservesMomentum2DCubicSpline)
{
  const Scene scene = test_support::scene_from_toml(
      test_support::elastic_box_toml(2, 0.02),
      {"initial.random_velocity=0.5", "initial.angular_velocity=[0, 0, 2.0]", "initial.spin_centre=[0.1, 0.5, 0]",
       "initial.position_jitter=0.1", "sph.kernel=cubic_spline", "time.end=10.0", "output.interval=0.01"});
  RunOptions opt;
  opt.out_dir = "free_body_2d";
  opt.quiet = true;
  opt.max_steps = 2000;
  const auto j = sph::run_sph_solid<2>(scene, opt);
  ASSERT_EQ(j["n_steps"].get<long>(), 2000);
  EXPECT_LT(j["momentum_drift_rel"].get<double>(), 1e-12);
  EXPECT_LT(j["angular_momentum_drift_rel"].get<double>(), 1e-12);
}

TEST(TotalLagrangianConservation, CantileverVibrationConservesEnergyOverTenPeriods)
{
  // A plane-strain cantilever (0.2 m x 1 m, base fixed) released with a uniform transverse
  // velocity, like the paper's cylinder: first bending period about 1 s.
  const Scene scene = test_support::scene_from_toml(
      test_support::elastic_box_toml(2, 0.025),
      {"initial.velocity=[0.5, 0, 0]", "boundary.fixed=[\"base\"]", "time.end=11.0", "output.interval=0.01",
       "time.courant=0.3"});
  RunOptions opt;
  opt.out_dir = "cantilever_energy";
  opt.quiet = true;
  const auto j = sph::run_sph_solid<2>(scene, opt);
  EXPECT_EQ(j["status"], "completed");
  // Count periods from zero crossings of the tip displacement.
  const auto csv = test_support::read_csv("cantilever_energy/sph/history.csv");
  const auto ux = csv.column("tip_displacement_x_m");
  int crossings = 0;
  for (std::size_t i = 1; i < ux.size(); ++i) crossings += (ux[i - 1] > 0) != (ux[i] > 0);
  EXPECT_GE(crossings, 20) << "fewer than 10 periods were simulated";
  EXPECT_LT(j["energy_error_rel"].get<double>(), 5e-3);  // issue 2: 0.5 % over 10 periods at Courant 0.3
}
