// Fluid regressions (issue 6): bitwise independence of the thread count, invariance under the
// Morton reordering and the Verlet skin (to round-off), and the step pipeline assembled from the
// scene (skipped passes are not built).
#include <gtest/gtest.h>

#include <omp.h>

#include "cases/case_reader.h"
#include "cases/scene.h"
#include "sph/fluid/fluid_solver.h"

using namespace sphfem;
using sph::fluid::FluidSolver;

namespace {

Scene scene_from(const std::string& body, const std::vector<std::string>& sets = {})
{
  const std::string text = "[case]\nphysics = \"fluid\"\ndimension = 2\n" + body +
                           "[time]\nend = 1.0\ncourant = 0.25\n[output]\ninterval = 0.01\nvtu = false\n";
  CaseReader r = CaseReader::from_string(text, "regression.toml", sets);
  return load_scene(r);
}

const char* kBox =
    "[domain]\nsize = [1.0, 1.0, 0.0]\nwalls = \"none\"\nperiodic = [\"x\", \"y\"]\n"
    "[fluid]\ndensity = 1000.0\nsound_speed = 10.0\nviscosity = 2.0\n"
    "[discretisation]\nspacing = 0.04\n[initial]\nrandom_velocity = 1.0\n";

const char* kTank =
    "[domain]\nsize = [1.0, 1.0, 0.0]\nwalls = \"open_top\"\n"
    "[fluid]\nblock_size = [0.4, 0.6, 0.0]\ndensity = 1000.0\nsound_speed = 20.0\ntension = \"cut\"\n"
    "[discretisation]\nspacing = 0.04\n[body]\ngravity = [0.0, -9.81, 0.0]\n";

std::vector<Eigen::Vector2d> by_id(const FluidSolver<2>& s)
{
  std::vector<Eigen::Vector2d> out(s.size());
  for (std::size_t a = 0; a < s.size(); ++a) out[s.id[a]] = s.unwrapped(a);  // wraps happen at list builds
  return out;
}

std::vector<Eigen::Vector2d> run(const Scene& scene, int steps, int threads)
{
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  FluidSolver<2> s(scene);
  for (int k = 0; k < steps; ++k) s.step(s.time_step());
  omp_set_num_threads(saved);
  return by_id(s);
}

double max_difference(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b)
{
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

}  // namespace

TEST(FluidRegression, BitwiseIndependentOfThreadCount)
{
  for (const char* body : {kBox, kTank}) {
    const Scene scene = scene_from(body, {"sph.smoothing=variable"});
    EXPECT_EQ(max_difference(run(scene, 120, 1), run(scene, 120, 2)), 0.0);
  }
}

TEST(FluidRegression, ReorderingAndSkinOnlyChangeRoundOff)
{
  // Different Morton periods and skins change the summation order only; after 120 steps the
  // positions agree to ~1e-12 of the spacing (round-off amplified by the flow), far below any
  // physical difference.
  const Scene ref = scene_from(kBox, {"sph.reorder_every=1000000", "sph.neighbour_skin=0.1"});
  const Scene often = scene_from(kBox, {"sph.reorder_every=1", "sph.neighbour_skin=0.1"});
  const Scene noskin = scene_from(kBox, {"sph.reorder_every=10", "sph.neighbour_skin=0"});
  const auto x0 = run(ref, 120, 2);
  EXPECT_LT(max_difference(x0, run(often, 120, 2)), 1e-9 * 0.04);
  EXPECT_LT(max_difference(x0, run(noskin, 120, 2)), 1e-9 * 0.04);
}

TEST(FluidRegression, PipelineSkipsWhatTheSceneDoesNotNeed)
{
  auto has = [](const std::vector<std::string>& passes, const std::string& what) {
    for (const auto& p : passes)
      if (p.rfind(what, 0) == 0) return true;
    return false;
  };
  const Scene inviscid = scene_from(kTank);
  FluidSolver<2> a(inviscid);
  EXPECT_FALSE(has(a.passes(), "velocity_gradient"));
  EXPECT_FALSE(has(a.passes(), "wall_velocity"));
  EXPECT_TRUE(has(a.passes(), "wall_pressure"));
  EXPECT_TRUE(has(a.passes(), "gravity"));
  EXPECT_TRUE(has(a.passes(), "density (Eq. 20)"));
  const Scene box = scene_from(kBox, {"sph.smoothing=variable"});
  FluidSolver<2> b(box);
  EXPECT_TRUE(has(b.passes(), "velocity_gradient"));
  EXPECT_FALSE(has(b.passes(), "gravity"));
  EXPECT_FALSE(has(b.passes(), "wall_pressure"));
  EXPECT_TRUE(has(b.passes(), "density+smoothing_length"));
}
