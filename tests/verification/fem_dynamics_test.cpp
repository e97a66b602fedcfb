// Dynamics of the FE reference against linear theory and the conservation laws (issue 3):
//  - a fixed-free bar released with a uniform axial velocity oscillates with the axial period 4L/c,
//    within 1 % on a fine mesh, and the error falls with refinement;
//  - a free elastic vibration conserves total energy within 0.5 % over 10 periods;
//  - a free body with random velocity and spin conserves linear and angular momentum to 1e-12.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "common/test_scenes.h"
#include "fem_reference/explicit_solid.h"

using namespace sphfem;

/// The suite runs one thread per test (ctest -j shares the cores; OpenMP barriers on an
/// oversubscribed machine cost milliseconds). Results do not depend on the thread count
/// (tests/unit/fem_patch_test.cpp, ThreadCountDoesNotChangeResults).
struct SingleThread {
  int previous = omp_get_max_threads();
  SingleThread() { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(previous); }
};

namespace {

// Plane-strain bar, length L = 1 m along y, one square element across, base fixed.
// nu = 0 (lambda = kappa - 2 mu / 3 = 0): a uniform axial field u_y(y, t) with free lateral faces is
// then an exact solution of linear elasticity (no Poisson coupling), so the slender-bar speed
// sqrt(E / rho) and the P-wave speed sqrt((kappa + 4/3 mu) / rho) coincide: c = sqrt(2 mu / rho).
// With v(0) = v0 along the axis and the base suddenly fixed, the tip displacement is a triangle wave
// of period 4 L / c and amplitude v0 L / c (strain v0 / c = 2.2e-4: linear regime).
constexpr double kL = 1.0, kMu = 1.0e6, kRho = 1000.0, kV0 = 0.01;

Scene bar_scene(int n_elements, const std::string& volumetric, double end)
{
  std::ostringstream os;
  const double h = kL / n_elements;
  os << "[case]\nname = \"bar\"\ndimension = 2\n[geometry]\nshape = \"box\"\nsize = [" << h << ", " << kL << ", " << h
     << "]\n[discretisation]\nspacing = " << h << "\n[material]\nmodel = \"neo_hookean\"\ndensity = " << kRho
     << "\nshear_modulus = " << kMu << "\nbulk_modulus = " << std::setprecision(17) << 2.0 / 3.0 * kMu
     << "\n[initial]\nvelocity = [0.0, " << kV0 << ", 0.0]\n[boundary]\nfixed = [\"base\"]\n[time]\nend = " << end
     << "\ncourant = 0.3\n[output]\ninterval = " << end / 100 << "\nvtu = false\nprogress_every = 100000000\n"
     << "[fem]\nvolumetric = \"" << volumetric << "\"\n";
  return test_support::scene_from_toml(os.str());
}

/// Period of the tip's axial displacement from its zero crossings (linear interpolation between
/// steps; crossings are spaced T/2) over `periods` periods.
double bar_period(int n_elements, const std::string& volumetric, double periods)
{
  const double c = std::sqrt(2.0 * kMu / kRho), T = 4.0 * kL / c;
  const Scene scene = bar_scene(n_elements, volumetric, periods * T);
  const NodeSet<2> nodes = build_node_set<2>(scene);
  fem::ExplicitSolid<2, materials::NeoHookean> s(scene, nodes,
                                                  materials::NeoHookean(scene.material.shear_modulus,
                                                                        scene.material.bulk_modulus));
  const std::size_t tip = tip_node<2>(scene, nodes);
  const double dt = s.time_step();
  s.internal_forces(false);
  s.accelerations();
  std::vector<double> crossings;
  double u_prev = 0.0;
  const long n_steps = static_cast<long>(std::ceil(periods * T / dt));
  for (long k = 1; k <= n_steps; ++k) {
    s.step(dt);
    const double u = s.x[tip][1] - nodes.X[tip][1];
    if (k > 1 && ((u_prev > 0.0) != (u > 0.0))) crossings.push_back((k - 1 + u_prev / (u_prev - u)) * dt);
    u_prev = u;
  }
  // Least-squares slope of t_j = t_0 + j T/2.
  const std::size_t m = crossings.size();
  EXPECT_GE(m, 2 * static_cast<std::size_t>(periods) - 1);
  double sj = 0, st = 0, sjj = 0, sjt = 0;
  for (std::size_t j = 0; j < m; ++j) {
    sj += j;
    st += crossings[j];
    sjj += double(j) * j;
    sjt += j * crossings[j];
  }
  const double slope = (m * sjt - sj * st) / (m * sjj - sj * sj);
  return 2.0 * slope;
}

}  // namespace

TEST(FemDynamics, BarAxialPeriodConverges)
{
  const SingleThread one_thread;
  const double c = std::sqrt(2.0 * kMu / kRho), T = 4.0 * kL / c;
  std::vector<double> errors;
  for (int n : {10, 20, 40, 80}) {
    const double Th = bar_period(n, "mean_dilatation", 4.0);
    errors.push_back(std::abs(Th - T) / T);
    std::printf("bar period: %3d elements: T_h = %.6e s, 4L/c = %.6e s, error %.3e\n", n, Th, T, errors.back());
  }
  // Issue 3: within 1 % at the fine mesh (80 elements along L).
  EXPECT_LT(errors.back(), 0.01);
  // ... and falling with refinement.
  for (std::size_t i = 1; i < errors.size(); ++i) EXPECT_LT(errors[i], errors[i - 1]) << "level " << i;
}

TEST(FemDynamics, FreeVibrationConservesEnergyOverTenPeriods)
{
  const SingleThread one_thread;
  // Energy error as io/solid_recorder.h defines it: max_t |E(t) - E(0)| / max(E(0), max K).
  // Bound 0.5 % (issue 3); the leap-frog error is O((omega dt)^2) and bounded (symplectic).
  const double c = std::sqrt(2.0 * kMu / kRho), T = 4.0 * kL / c;
  for (const char* vol : {"mean_dilatation", "full"}) {
    const Scene scene = bar_scene(40, vol, 10.0 * T);
    RunOptions opt;
    opt.out_dir = std::string("fem_bar_energy_") + vol;
    opt.quiet = true;
    const auto j = fem::run_fem_solid<2>(scene, opt);
    EXPECT_EQ(j["status"], "completed");
    std::printf("bar, 40 elements, %s, 10 periods: energy error %.3e\n", vol, j["energy_error_rel"].get<double>());
    EXPECT_LT(j["energy_error_rel"].get<double>(), 5e-3) << vol;
  }
  // 3-D cantilever (the oscillating cylinder's set-up on a box): transverse velocity, base fixed,
  // ten periods of its first bending mode (~1 s).
  const Scene scene = test_support::scene_from_toml(
      test_support::elastic_box_toml(3, 0.1),
      {"initial.velocity=[0.5, 0, 0]", "boundary.fixed=[\"base\"]", "time.end=10.0", "output.interval=0.05"});
  RunOptions opt;
  opt.out_dir = "fem_cantilever_energy";
  opt.quiet = true;
  const auto j = fem::run_fem_solid<3>(scene, opt);
  std::printf("3-D cantilever, 10 s: energy error %.3e\n", j["energy_error_rel"].get<double>());
  EXPECT_LT(j["energy_error_rel"].get<double>(), 5e-3);
}

TEST(FemDynamics, FreeBodyConservesMomentum)
{
  const SingleThread one_thread;
  // Momentum drift relative to sum_a m_a |v_a(0)|, angular about the origin relative to
  // sum_a m_a |x_a x v_a| (io/solid_recorder.h). Sum_a f_a = 0 and sum_a x_a x f_a = 0 hold to
  // rounding for the F-bar and the full forces (tests/unit/fem_patch_test.cpp), and kick-drift-kick
  // preserves both exactly; 2000 steps of rounding stay far below 1e-12.
  for (const char* vol : {"mean_dilatation", "full"}) {
    const Scene scene = test_support::scene_from_toml(
        test_support::elastic_box_toml(3, 0.05),
        {"initial.random_velocity=0.5", "initial.angular_velocity=[0.3, -0.2, 1.5]",
         "initial.spin_centre=[0.1, 0.5, 0.1]", "initial.position_jitter=0.1", "time.end=10.0",
         "output.interval=0.01", std::string("fem.volumetric=\"") + vol + "\""});
    RunOptions opt;
    opt.out_dir = std::string("fem_free_body_") + vol;
    opt.quiet = true;
    opt.max_steps = 2000;
    const auto j = fem::run_fem_solid<3>(scene, opt);
    ASSERT_EQ(j["n_steps"].get<long>(), 2000);
    std::printf("free body, %s: momentum drift %.2e, angular momentum drift %.2e, energy error %.2e\n", vol,
                j["momentum_drift_rel"].get<double>(), j["angular_momentum_drift_rel"].get<double>(),
                j["energy_error_rel"].get<double>());
    EXPECT_LT(j["momentum_drift_rel"].get<double>(), 1e-12) << vol;
    EXPECT_LT(j["angular_momentum_drift_rel"].get<double>(), 1e-12) << vol;
  }
  // 2-D (plane strain): spin about z.
  const Scene scene = test_support::scene_from_toml(
      test_support::elastic_box_toml(2, 0.02),
      {"initial.random_velocity=0.5", "initial.angular_velocity=[0, 0, 2.0]", "initial.spin_centre=[0.1, 0.5, 0]",
       "initial.position_jitter=0.1", "time.end=10.0", "output.interval=0.01"});
  RunOptions opt;
  opt.out_dir = "fem_free_body_2d";
  opt.quiet = true;
  opt.max_steps = 2000;
  const auto j = fem::run_fem_solid<2>(scene, opt);
  EXPECT_LT(j["momentum_drift_rel"].get<double>(), 1e-12);
  EXPECT_LT(j["angular_momentum_drift_rel"].get<double>(), 1e-12);
}
