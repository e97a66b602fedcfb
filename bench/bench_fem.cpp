// Micro-benchmarks of the deal.II-built explicit FE reference (issue 7): the internal-force pass
// (F / F-bar at the 8 Gauss points, the shared materials/ law, P : grad N gathered to the nodes)
// for the neo-Hookean and J2 laws, mean dilatation and full integration, and a whole step.
// Counter: ns per element (per iteration). Built only with deal.II (bench/CMakeLists.txt).
#include <benchmark/benchmark.h>

#include <fmt/format.h>

#include "common/test_scenes.h"
#include "fem_reference/explicit_solid.h"

using namespace sphfem;

namespace {

// A 3-D box of (n-1)^3 hexahedra, spacing 0.02 m, the materials of the two paper cases.
std::string box_case(int n, const std::string& model, const std::string& volumetric)
{
  const double dx = 0.02;
  const double L = dx * (n - 1);
  const std::string material =
      model == "neo_hookean"
          ? "model = \"neo_hookean\"\ndensity = 1100.0\nshear_modulus = 0.3571e6\nbulk_modulus = 1.67e6\n"
          : "model = \"j2_plasticity\"\ndensity = 8930.0\nyoungs_modulus = 117e9\npoisson_ratio = 0.35\n"
            "yield_stress = 0.4e9\nhardening_modulus = 0.1e9\n";
  return fmt::format("[case]\nname = \"bench\"\n[geometry]\nshape = \"box\"\nsize = [{0}, {0}, {0}]\n"
                     "[discretisation]\nspacing = {1}\n[material]\n{2}[time]\nend = 1.0\ncourant = 0.3\n"
                     "[output]\ninterval = 1.0\nvtu = false\n[fem]\nvolumetric = \"{3}\"\n",
                     L, dx, material, volumetric);
}

template <class Fn>
void with_solid(const std::string& model, const std::string& volumetric, int n, Fn&& fn)
{
  const Scene scene = test_support::scene_from_toml(box_case(n, model, volumetric));
  const NodeSet<3> nodes = build_node_set<3>(scene);
  const auto material = materials::make_solid_material(scene.material);
  std::visit(
      [&](const auto& law) {
        using Law = std::decay_t<decltype(law)>;
        fem::ExplicitSolid<3, Law> solid(scene, nodes, law);
        // A smooth deformation large enough to yield the J2 law (shear ~ 5 %), so the return map runs.
        for (std::size_t a = 0; a < nodes.size(); ++a) {
          const auto& X = nodes.X[a];
          solid.x[a] = X + 0.05 * Eigen::Vector3d(X.y() + 0.1 * std::sin(3 * X.z()), 0.5 * X.x() * X.z(), -0.2 * X.y());
        }
        fn(solid);
      },
      material);
}

void set_counters(benchmark::State& state, std::size_t n_elements)
{
  state.counters["ns_per_element"] = benchmark::Counter(
      static_cast<double>(n_elements) * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["elements"] = static_cast<double>(n_elements);
}

void BM_FEM_InternalForce(benchmark::State& state, const std::string& model, const std::string& volumetric)
{
  with_solid(model, volumetric, static_cast<int>(state.range(0)), [&](auto& solid) {
    for (auto _ : state) benchmark::DoNotOptimize(solid.internal_forces(false));
    set_counters(state, solid.geometry().n_cells);
  });
}
BENCHMARK_CAPTURE(BM_FEM_InternalForce, neo_hookean_mean_dilatation, std::string("neo_hookean"),
                  std::string("mean_dilatation"))
    ->Arg(16)->Arg(31)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FEM_InternalForce, neo_hookean_full, std::string("neo_hookean"), std::string("full"))
    ->Arg(31)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FEM_InternalForce, j2_mean_dilatation, std::string("j2_plasticity"),
                  std::string("mean_dilatation"))
    ->Arg(31)->Unit(benchmark::kMillisecond);

void BM_FEM_Step(benchmark::State& state, const std::string& model)
{
  with_solid(model, "mean_dilatation", static_cast<int>(state.range(0)), [&](auto& solid) {
    const double dt = solid.time_step();
    for (auto _ : state) solid.step(dt);
    set_counters(state, solid.geometry().n_cells);
  });
}
BENCHMARK_CAPTURE(BM_FEM_Step, neo_hookean, std::string("neo_hookean"))->Arg(31)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FEM_Step, j2_plasticity, std::string("j2_plasticity"))->Arg(31)->Unit(benchmark::kMillisecond);

}  // namespace
