// Micro-benchmarks of the weakly compressible SPH fluid (issues 6, 7): cost of a whole leap-frog step
// (FluidSolver::step: kick-drift, neighbour list, density, pressure, walls, forces, kick) in
// nanoseconds per particle-step, with the neighbour search included; the force passes alone
// (FluidSolver::compute_forces); the neighbour search alone.
//  - skin 0: the cell-list search runs every step (upper bound of the step cost);
//  - skin 0.1 (the default): Verlet rows rebuilt after a half-skin move, the search amortised.
// Scenes: the 3-D dam break past a cylinder (cases/dam_break_cylinder, spacing 0.025 m here, the
// default 0.0125 m with --benchmark_filter=.../12) and a 3-D periodic box with random velocities
// (inviscid and viscous, to show what the viscous pass costs). Counters: ns per particle (fluid +
// boundary) and per fluid particle, from the wall-clock time (UseRealTime: the process CPU time
// would hide the OpenMP threads). Run with OMP_NUM_THREADS=1 and 2 on idle cores: the counters are
// wall-clock rates. Target (issue 13 item 3, timed by `sphfem bench --solvers fluid` at the spacings
// 25 and 20 mm): at most 250 ns per fluid particle-step at 2 threads, neighbour search included.
// Inviscid walls keep only their fluid neighbours in their rows (BoundaryRows::partners_only).
// The dam break starts from rest, so its Verlet rows are rebuilt rarely in the benchmark; a whole
// run rebuilds them every ~3.6 steps (summary.json: neighbour_list_builds, cpu_ns_per_particle_step).
#ifdef SPHFEM_HAVE_FLUIDS
#include <benchmark/benchmark.h>

#include <string>

#include <fmt/format.h>

#include "cases/case_reader.h"
#include "cases/scene.h"
#include "sph/fluid/fluid_solver.h"

using namespace sphfem;

namespace {

void set_fluid_counters(benchmark::State& state, const sph::fluid::FluidSolver<3>& s)
{
  auto per = [&](std::size_t n) {
    return benchmark::Counter(static_cast<double>(n) * 1e-9,
                              benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  };
  state.counters["ns_per_particle"] = per(s.size());
  state.counters["ns_per_fluid_particle"] = per(s.n_fluid());
  state.counters["particles"] = static_cast<double>(s.size());
  state.counters["fluid"] = static_cast<double>(s.n_fluid());
  state.counters["neighbours"] = s.mean_neighbours();
  state.counters["list_builds"] = static_cast<double>(s.list_builds());
}

template <class MakeScene>
void run_steps(benchmark::State& state, MakeScene&& make)
{
  const Scene scene = make();  // outlives the solver (it keeps a reference)
  sph::fluid::FluidSolver<3> s(scene);
  const double dt = s.time_step();
  // Leave the t = 0 state (the fluid starts at rest with p = 0 in the dam break).
  for (int k = 0; k < 20; ++k) s.step(dt);
  for (auto _ : state) s.step(dt);
  set_fluid_counters(state, s);
}

// The source tree from this file's path (bench/bench_fluid.cpp), so no build-system define is needed.
std::string source_dir()
{
  const std::string self = __FILE__;
  return self.substr(0, self.rfind("/bench/"));
}

Scene dam_break_cylinder(double spacing, double skin)
{
  return load_scene(source_dir() + "/cases/dam_break_cylinder/case.toml",
                    {fmt::format("discretisation.spacing={}", spacing), fmt::format("sph.neighbour_skin={}", skin),
                     "output.vtu=false"});
}

Scene periodic_box(double viscosity, double skin)
{
  // 30^3 = 27000 particles, h = 1.2 dx as in the dam-break case (~58 neighbours).
  const std::string text = fmt::format(
      "[case]\nphysics = \"fluid\"\ndimension = 3\n[domain]\nsize = [0.3, 0.3, 0.3]\nwalls = \"none\"\n"
      "periodic = [\"x\", \"y\", \"z\"]\n[fluid]\ndensity = 1000.0\nsound_speed = 10.0\nviscosity = {}\n"
      "[discretisation]\nspacing = 0.01\n[initial]\nrandom_velocity = 1.0\nseed = 3\n"
      "[time]\nend = 1.0\ncourant = 0.25\n[output]\ninterval = 0.01\nvtu = false\n"
      "[sph]\nsmoothing_ratio = 1.2\nneighbour_skin = {}\n",
      viscosity, skin);
  CaseReader r = CaseReader::from_string(text, "bench_fluid.toml");
  return load_scene(r);
}

}  // namespace

// Arg: spacing in mm (25: 4.6k fluid particles, 20: 9.2k, the two `sphfem bench` spacings; 12 = 12.5 mm,
// the case default, 37.6k fluid).
static void BM_FluidStep_DamBreakCylinder(benchmark::State& state, double skin)
{
  const double spacing = state.range(0) == 12 ? 0.0125 : 1e-3 * static_cast<double>(state.range(0));
  run_steps(state, [&] { return dam_break_cylinder(spacing, skin); });
}
BENCHMARK_CAPTURE(BM_FluidStep_DamBreakCylinder, search_every_step, 0.0)->Arg(25)->Arg(20)->Arg(12)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_FluidStep_DamBreakCylinder, verlet_skin_0.1, 0.1)->Arg(25)->Arg(20)->Arg(12)->Unit(benchmark::kMillisecond)->UseRealTime();

static void BM_FluidStep_PeriodicBox(benchmark::State& state, double viscosity, double skin)
{
  run_steps(state, [&] { return periodic_box(viscosity, skin); });
}
BENCHMARK_CAPTURE(BM_FluidStep_PeriodicBox, inviscid_search_every_step, 0.0, 0.0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_FluidStep_PeriodicBox, inviscid_verlet_skin_0.1, 0.0, 0.1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_FluidStep_PeriodicBox, viscous_verlet_skin_0.1, 1.0, 0.1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The force passes alone (density, pressure, walls, forces; no search, no time integration) on
// the rows of the last build: what a step costs besides the kick-drift and the neighbour list.
template <class MakeScene>
void run_force_passes(benchmark::State& state, MakeScene&& make)
{
  const Scene scene = make();
  sph::fluid::FluidSolver<3> s(scene);
  const double dt = s.time_step();
  for (int k = 0; k < 20; ++k) s.step(dt);
  for (auto _ : state) {
    s.compute_forces();
    benchmark::DoNotOptimize(s.acc.data());
  }
  set_fluid_counters(state, s);
}
static void BM_FluidForcePasses_DamBreakCylinder(benchmark::State& state)
{
  run_force_passes(state, [&] { return dam_break_cylinder(1e-3 * static_cast<double>(state.range(0)), 0.1); });
}
BENCHMARK(BM_FluidForcePasses_DamBreakCylinder)->Arg(25)->Arg(20)->Unit(benchmark::kMillisecond)->UseRealTime();
static void BM_FluidForcePasses_PeriodicBox(benchmark::State& state, double viscosity)
{
  run_force_passes(state, [&] { return periodic_box(viscosity, 0.1); });
}
BENCHMARK_CAPTURE(BM_FluidForcePasses_PeriodicBox, inviscid, 0.0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_FluidForcePasses_PeriodicBox, viscous, 1.0)->Unit(benchmark::kMillisecond)->UseRealTime();

// The neighbour search alone (cell list + CSR rows), at the radius of the default skin.
static void BM_FluidNeighbourList(benchmark::State& state)
{
  const Scene scene = periodic_box(0.0, 0.1);
  sph::fluid::FluidSolver<3> s(scene);
  sph::fluid::NeighbourList<3> list;
  const double radius = s.neighbour_list().radius();
  for (auto _ : state) {
    list.build(s.x, radius, s.box(), s.n_fluid());
    benchmark::DoNotOptimize(list.rows().index.data());
  }
  set_fluid_counters(state, s);
}
BENCHMARK(BM_FluidNeighbourList)->Unit(benchmark::kMillisecond)->UseRealTime();

// The neighbour search of the dam break (fluid rows and the boundary rows next to the fluid, in the
// solver's boundary-row mode), at the radius of the default skin.
static void BM_FluidNeighbourList_DamBreakCylinder(benchmark::State& state)
{
  const Scene scene = dam_break_cylinder(1e-3 * static_cast<double>(state.range(0)), 0.1);
  sph::fluid::FluidSolver<3> s(scene);
  sph::fluid::NeighbourList<3> list;
  const auto& used = s.neighbour_list();
  for (auto _ : state) {
    list.build(s.x, used.radius(), s.box(), s.n_fluid(), used.boundary_rows());
    benchmark::DoNotOptimize(list.rows().index.data());
  }
  set_fluid_counters(state, s);
}
BENCHMARK(BM_FluidNeighbourList_DamBreakCylinder)->Arg(25)->Arg(20)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif
