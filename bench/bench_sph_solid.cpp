// Micro-benchmarks of the total-Lagrangian SPH solid (issue 7): neighbour search build,
// corrected-gradient set-up, the F + stress pass (Eq. 16, 18), the force pass (Eq. 17), a whole
// step, and the cost of declared-but-unused passes against the bare core passes.
// Counters: ns per particle (per iteration) and neighbours per particle.
#include <benchmark/benchmark.h>

#include <random>

#include <fmt/format.h>

#include "common/test_scenes.h"
#include "sph/total_lagrangian.h"

using namespace sphfem;

namespace {

// A 3-D box of n^3 nodes (spacing 0.02 m) with h = ratio x spacing: 58 neighbours per interior
// particle at ratio 1.2 (the issue-7 target's 50-60), 73 at 1.3.
std::string box_case(int n, const std::string& model, double ratio)
{
  const double dx = 0.02;
  const double L = dx * (n - 1);
  std::string material = model == "neo_hookean"
                             ? "model = \"neo_hookean\"\ndensity = 1100.0\nshear_modulus = 0.3571e6\nbulk_modulus = 1.67e6\n"
                             : "model = \"j2_plasticity\"\ndensity = 8930.0\nyoungs_modulus = 117e9\npoisson_ratio = 0.35\n"
                               "yield_stress = 0.4e9\nhardening_modulus = 0.1e9\n";
  return fmt::format("[case]\nname = \"bench\"\n[geometry]\nshape = \"box\"\nsize = [{0}, {0}, {0}]\n"
                     "[discretisation]\nspacing = {1}\n[material]\n{2}[time]\nend = 1.0\ncourant = 0.3\n"
                     "[output]\ninterval = 1.0\nvtu = false\n[sph]\nsmoothing_ratio = {3}\n",
                     L, dx, material, ratio);
}

// Benchmark arguments: {n, 10 x smoothing ratio}; the ratio defaults to 1.3.
template <class Fn>
void with_solid(const std::string& model, const benchmark::State& state, Fn&& fn)
{
  const int n = static_cast<int>(state.range(0));
  const double ratio = state.range(1) > 0 ? 0.1 * static_cast<double>(state.range(1)) : 1.3;
  const Scene scene = test_support::scene_from_toml(box_case(n, model, ratio));
  const NodeSet<3> nodes = build_node_set<3>(scene);
  const auto material = materials::make_solid_material(scene.material);
  std::visit(
      [&](const auto& law) {
        using Law = std::decay_t<decltype(law)>;
        sph::TotalLagrangianSolid<3, Law> solid(scene, nodes, law);
        // A smooth non-trivial deformation so the stress is not zero.
        for (std::size_t a = 0; a < nodes.size(); ++a) {
          const auto& X = nodes.X[a];
          solid.x[a] = X + 0.01 * Eigen::Vector3d(std::sin(3 * X.y()), 0.5 * X.x() * X.z(), -0.2 * X.y());
        }
        fn(solid, nodes);
      },
      material);
}

void set_counters(benchmark::State& state, std::size_t n, double neighbours)
{
  // Inverted rate of n * 1e-9 per iteration = nanoseconds per particle (printed with an "s" suffix).
  state.counters["ns_per_particle"] =
      benchmark::Counter(static_cast<double>(n) * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                                            benchmark::Counter::kInvert);
  state.counters["neighbours"] = neighbours;
  state.counters["particles"] = static_cast<double>(n);
}

}  // namespace

static void BM_NeighbourSearch(benchmark::State& state)
{
  const int n = static_cast<int>(state.range(0));
  const auto nodes = make_box_divisions<3>(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(1.0), {n - 1, n - 1, n - 1});
  const double radius = 2.6 / (n - 1);
  double mean = 0;
  for (auto _ : state) {
    auto rows = sph::find_neighbours<3>(nodes.X, radius);
    mean = rows.mean_row_size();
    benchmark::DoNotOptimize(rows.index.data());
  }
  set_counters(state, nodes.size(), mean);
}
BENCHMARK(BM_NeighbourSearch)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond);

static void BM_ReferenceGradients(benchmark::State& state)
{
  const int n = static_cast<int>(state.range(0));
  const auto nodes = make_box_divisions<3>(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(1.0), {n - 1, n - 1, n - 1});
  const sph::Kernel<3> kernel(sph::KernelType::wendland_c2, 1.3 / (n - 1));
  double mean = 0;
  for (auto _ : state) {
    auto rg = sph::compute_reference_gradients<3>(nodes.X, nodes.volume, kernel, true);
    mean = rg.rows.mean_row_size();
    benchmark::DoNotOptimize(rg.kernel_factor.data());
  }
  set_counters(state, nodes.size(), mean);
}
BENCHMARK(BM_ReferenceGradients)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond);

static void BM_TL_DeformationAndStress(benchmark::State& state, const std::string& model)
{
  with_solid(model, state, [&](auto& solid, const auto& nodes) {
    for (auto _ : state) benchmark::DoNotOptimize(solid.deformation_and_stress(false));
    set_counters(state, nodes.size(), solid.gradients().rows.mean_row_size());
  });
}
BENCHMARK_CAPTURE(BM_TL_DeformationAndStress, neo_hookean, std::string("neo_hookean"))->Args({30, 12})->Args({30, 13});
BENCHMARK_CAPTURE(BM_TL_DeformationAndStress, j2_plasticity, std::string("j2_plasticity"))->Args({30, 13});

static void BM_TL_InternalForce(benchmark::State& state, const std::string& model)
{
  with_solid(model, state, [&](auto& solid, const auto& nodes) {
    solid.deformation_and_stress(false);
    for (auto _ : state) {
      solid.accelerations();
      benchmark::DoNotOptimize(solid.acc.data());
    }
    set_counters(state, nodes.size(), solid.gradients().rows.mean_row_size());
  });
}
BENCHMARK_CAPTURE(BM_TL_InternalForce, neo_hookean, std::string("neo_hookean"))->Args({30, 12})->Args({30, 13});

// A whole leap-frog step as the solver runs it: the scene declares no gravity, no fixed nodes,
// no wall, so those passes are not assembled.
static void BM_TL_Step(benchmark::State& state, const std::string& model)
{
  with_solid(model, state, [&](auto& solid, const auto& nodes) {
    solid.deformation_and_stress(false);
    solid.accelerations();
    const double dt = 1e-7;
    for (auto _ : state) solid.step(dt);
    set_counters(state, nodes.size(), solid.gradients().rows.mean_row_size());
  });
}
BENCHMARK_CAPTURE(BM_TL_Step, neo_hookean, std::string("neo_hookean"))
    ->Args({12, 12})
    ->Args({20, 12})
    ->Args({30, 12})
    ->Args({30, 13});
BENCHMARK_CAPTURE(BM_TL_Step, j2_plasticity, std::string("j2_plasticity"))->Args({30, 12})->Args({30, 13});

// The same step composed by hand from the core passes only (four fork/joins), as a build without
// the optional passes would run it: BM_TL_Step/neo_hookean/30 (the fused step, one parallel region,
// sph/total_lagrangian.cpp fused_step) must be no slower (skip-cost check).
static void BM_TL_CorePassesOnly(benchmark::State& state)
{
  with_solid("neo_hookean", state, [&](auto& solid, const auto& nodes) {
    solid.deformation_and_stress(false);
    solid.accelerations();
    const double dt = 1e-7, half = 0.5 * dt;
    const std::size_t n = nodes.size();
    for (auto _ : state) {
#pragma omp parallel for schedule(static)
      for (std::size_t a = 0; a < n; ++a) {
        solid.v[a] += half * solid.acc[a];
        solid.x[a] += dt * solid.v[a];
      }
      solid.deformation_and_stress(true, /*with_energy=*/false);  // as step() between outputs
      solid.accelerations();
#pragma omp parallel for schedule(static)
      for (std::size_t a = 0; a < n; ++a) solid.v[a] += half * solid.acc[a];
    }
    set_counters(state, n, solid.gradients().rows.mean_row_size());
  });
}
BENCHMARK(BM_TL_CorePassesOnly)->Args({30, 13});
