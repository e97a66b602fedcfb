// The fluid's exit-3 paths (issue 15 item 6) and their messages: step, time, particle and quantity.
// A non-finite density or acceleration (FluidSolver::check_finite) is not reached by a valid case
// (a runaway flings a particle away first: FluidSolver::check_runaway, the CLI test
// cli.fluid_runaway_exit_code with tests/cli/unstable_cases/fluid_runaway.toml), so these inject the
// non-finite value into a small block of water at rest and take one step.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <regex>

#include "cases/run_control.h"
#include "cases/scene.h"
#include "sph/fluid/fluid_solver.h"

using namespace sphfem;

namespace {

Scene block_at_rest()
{
  return load_scene(std::string(SPHFEM_SOURCE_DIR) + "/tests/cli/good_cases/fluid_block_at_rest.toml");
}

std::string step_message(sph::fluid::FluidSolver<3>& s)
{
  try {
    s.step(s.time_step());
  } catch (const InstabilityError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(FluidExitPaths, NonFiniteDensityNamesStepTimeParticleAndQuantity)
{
  const Scene scene = block_at_rest();
  sph::fluid::FluidSolver<3> s(scene);
  const std::size_t a = s.n_fluid() / 2;
  s.mass[a] = std::numeric_limits<double>::quiet_NaN();  // its neighbours' summation density (Eq. 20) is NaN
  const std::string m = step_message(s);
  EXPECT_TRUE(std::regex_search(m, std::regex(R"(^unstable at step 1 \(t = [0-9.e+-]+ s\): fluid particle [0-9]+ has a )"
                                              R"(non-finite (density|acceleration) \(rho = )")))
      << m;
}

TEST(FluidExitPaths, NonFiniteVelocityIsCaughtBeforeTheNeighbourSearch)
{
  const Scene scene = block_at_rest();
  sph::fluid::FluidSolver<3> s(scene);
  const std::size_t a = 3;
  s.v[a][1] = std::numeric_limits<double>::infinity();
  const std::string m = step_message(s);
  EXPECT_TRUE(std::regex_search(
      m, std::regex(R"(^unstable at step 1 \(t = [0-9.e+-]+ s\): fluid particle [0-9]+ has a non-finite velocity or position)")))
      << m;
}

TEST(FluidExitPaths, DriftLongerThanTheSupportIsARunaway)
{
  // One step at |v| = 4h / dt drifts twice the kernel support: named with the speed and c0.
  const Scene scene = block_at_rest();
  sph::fluid::FluidSolver<3> s(scene);
  const std::size_t a = 5;
  s.v[a][0] = 4.0 * s.smoothing_length() / s.time_step();
  const std::string m = step_message(s);
  EXPECT_TRUE(std::regex_search(m, std::regex(R"(^unstable at step 1 \(t = [0-9.e+-]+ s\): fluid particle [0-9]+ moved )"
                                              R"([0-9.e+-]+ m in one step, more than the kernel support 2h)")))
      << m;
}
