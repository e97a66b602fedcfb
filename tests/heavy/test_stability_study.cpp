// Long stability studies (issue 7 item 4), `heavy` label: the 100-period energy drift, Courant
// limits at finer resolutions and for the plastic Taylor bar, and the resolution dependence of the
// hourglass control's accuracy effect. Results go to stability/<study>.json (and
// $SPHFEM_STABILITY_OUT: scripts/stability.sh) for reports/stability.py; the short tests are in
// tests/verification/test_stability.cpp.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <utility>

#include "cases/initial_conditions.h"
#include "common/stability_tools.h"
#include "sph/stable_step.h"
#include "common/test_scenes.h"
#include "sph/total_lagrangian.h"

using namespace sphfem;

namespace {

using Solid2 = sph::TotalLagrangianSolid<2, materials::NeoHookean>;

const std::vector<std::string> kCantilever = {"initial.velocity=[0.5, 0, 0]", "boundary.fixed=[\"base\"]"};

std::string read_case(const std::string& name)
{
  std::ifstream is(std::string(SPHFEM_SOURCE_DIR) + "/cases/" + name + "/case.toml");
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

template <int dim, class Law>
double linear_courant_limit(const Scene& scene, const NodeSet<dim>& nodes, const Law& law)
{
  sph::TotalLagrangianSolid<dim, Law> s(scene, nodes, law);
  const auto fixed = fixed_node_mask<dim>(scene, nodes);
  const double lambda = stability::max_eigenvalue<dim>(
      s.x, s.acc, [&] { s.deformation_and_stress(false); s.accelerations(); }, s.mass, fixed, nodes.min_edge_length, 150);
  return 2.0 * stability::wave_speed(scene) / (nodes.min_edge_length * std::sqrt(lambda));
}

/// The linearised limit 2 c / (l_min omega_max(x(t))) about the states x(t) of the run itself
/// (stepped at the case's Courant number), every `every` s up to `t_end`; returns the smallest and
/// the time it occurs. Leap-frog on a slowly varying linear system is stable while dt omega_max(t)
/// <= 2 at every t (frozen coefficients: the bending motion is ~300 times slower than the highest
/// mode), so this minimum, not the limit about X, is what the bisection measures.
template <int dim, class Law>
std::pair<double, double> trajectory_courant_limit(const Scene& scene, const NodeSet<dim>& nodes, const Law& law,
                                                   double t_end, double every)
{
  sph::TotalLagrangianSolid<dim, Law> s(scene, nodes, law);
  const auto fixed = fixed_node_mask<dim>(scene, nodes);
  s.deformation_and_stress(true);
  s.accelerations();
  const double dt = s.time_step(), c = stability::wave_speed(scene), l = nodes.min_edge_length;
  std::pair<double, double> best{std::numeric_limits<double>::infinity(), 0.0};
  double t = 0.0, next = 0.0;
  while (t <= t_end + 0.5 * dt) {
    if (t >= next - 0.5 * dt) {
      const double lambda = stability::max_eigenvalue<dim>(
          s.x, s.acc, [&] { s.deformation_and_stress(false); s.accelerations(); }, s.mass, fixed, l, 150);
      const double alpha = 2.0 * c / (l * std::sqrt(lambda));
      if (alpha < best.first) best = {alpha, t};
      next += every;
    }
    s.step(dt);
    t += dt;
  }
  return best;
}

}  // namespace

// 100 periods of the coarse plane-strain cantilever (dx = 0.05 m, 105 nodes, Courant 0.3, 3.4e5
// steps). Leap-frog is symplectic: the energy error oscillates, bounded, with no secular growth (it
// conserves a modified energy to O(dt^2) over exponentially long times; Hairer, Lubich & Wanner,
// Geometric Numerical Integration, 2006, Thm. IX.8.1), and round-off adds a random walk of
// ~ eps sqrt(N) ~ 1e-13. Compared: the first and the last 10 periods. A drift of even 1e-6 E0 per
// period would add 1e-4 E0 over the run, twice the measured error, so the bounds are: the last
// window's largest error at most 1.5 times the first's, and the window means within a quarter of
// the first window's largest error.
// Measured (steps driven directly; the run() recorder rewrites history.csv on every row, which made
// this 600 s): first window max 8.2e-5 mean 5.2e-5, last window max 7.0e-5 mean 4.8e-5.
TEST(StabilityLongRun, CantileverHundredPeriodsHasNoSecularEnergyDrift)
{
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(2, 0.05), kCantilever);
  const NodeSet<2> nodes = build_node_set<2>(scene);
  Solid2 s(scene, nodes, materials::NeoHookean(scene.material.shear_modulus, scene.material.bulk_modulus));
  const std::size_t tip = tip_node<2>(scene, nodes);
  auto energy = [&] {
    const double U = s.deformation_and_stress(false);
    double K = 0.0;
    for (std::size_t a = 0; a < s.x.size(); ++a) K += 0.5 * s.mass[a] * s.v[a].squaredNorm();
    return K + U;
  };
  const double E0 = energy();
  s.accelerations();
  const double dt = s.time_step(), end = 115.0;  // first period 1.12 s, mean 1.11 s: > 100 periods
  const long n = std::lround(end / dt), every = 20;
  std::vector<double> t, err, ux;
  const auto t_start = std::chrono::steady_clock::now();
  for (long k = 1; k <= n; ++k) {
    s.step(dt);
    if (k % every == 0) {
      t.push_back(k * dt);
      err.push_back(energy() / E0 - 1.0);
      ux.push_back(s.x[tip][0] - nodes.X[tip][0]);
      s.accelerations();  // energy() re-evaluated the stress; keep acc consistent (same values)
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  const auto z = stability::zero_crossings(t, ux);
  ASSERT_GE(z.size(), 201u) << "fewer than 100 periods";
  const double period = 2.0 * (z.back() - z.front()) / static_cast<double>(z.size() - 1);
  auto window = [&](double from, double to) {
    double mx = 0.0, mean = 0.0;
    int count = 0;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i] >= from && t[i] < to) {
        mx = std::max(mx, std::abs(err[i]));
        mean += err[i];
        ++count;
      }
    return std::make_pair(mx, mean / std::max(count, 1));
  };
  const auto first = window(0.0, 10.0 * period);
  const auto last = window(t.back() - 10.0 * period, t.back() + 1.0);
  EXPECT_LT(last.first, 1.5 * first.first);
  EXPECT_LT(std::abs(last.second - first.second), 0.25 * first.first);
  EXPECT_LT(stability::max_abs(err), 5e-3);  // the issue-2 bound, held over 100 periods
  nlohmann::json out = {{"spacing_m", scene.spacing},
                        {"n_nodes", nodes.size()},
                        {"courant", scene.time.courant},
                        {"dt_s", dt},
                        {"steps", n},
                        {"periods", (z.size() - 1) / 2.0},
                        {"period_s", period},
                        {"first10_max_energy_error_rel", first.first},
                        {"first10_mean_energy_error_rel", first.second},
                        {"last10_max_energy_error_rel", last.first},
                        {"last10_mean_energy_error_rel", last.second},
                        {"max_energy_error_rel", stability::max_abs(err)},
                        {"wall_s", wall},
                        {"time_s", stability::every_kth(t, 25)},
                        {"energy_error_rel", stability::every_kth(err, 25)},
                        {"tip_x_m", stability::every_kth(ux, 25)}};
  stability::record_result("long_run.json", "cantilever_2d_100_periods", out);
}

// Courant limits at finer resolutions than the verification tests: the 2-D cantilever dx = 0.025 m
// (bracket of alpha_lin about X, tolerance 2 %), and the 3-D cylinder as shipped (dx = 0.08 m,
// h = 1.0 dx) against the linearised limit along its own run (below). Measured (issue 12): [1.5086,
// 1.5105] against alpha_lin 1.5094; cylinder [1.8356, 1.8393] against 1.9123 about X and 1.8268
// along the run (at t = 0.90 s, near the largest bending; the unstable probes blow up at 0.93-1.12 s).
// (Before issue 12 the cylinder ran at h = 1.3 dx: [2.3957, 2.4029] against 2.3964 about X.)
TEST(StabilityCourantStudy, FinerResolutionsMatchTheLinearisedLimit)
{
  struct Case {
    std::string key, toml;
    std::vector<std::string> overrides;
    int dim;
    long steps;
    double tolerance;
  };
  const std::vector<Case> cases = {
      {"sph_2d_cantilever_dx0.025", test_support::elastic_box_toml(2, 0.025), kCantilever, 2, 4000, 0.02},
      // The case as shipped (h = 1.0 dx, dx = 0.08 m; the spacing is restated so the key stays true).
      {"sph_3d_cylinder_dx0.08", read_case("oscillating_cylinder"), {"discretisation.spacing=0.08"}, 3, 2000, 0.02}};
  for (const auto& c : cases) {
    const Scene scene = test_support::scene_from_toml(c.toml, c.overrides);
    const materials::NeoHookean law(scene.material.shear_modulus, scene.material.bulk_modulus);
    double l = 0.0, linear = 0.0;
    std::size_t n_nodes = 0;
    std::function<nlohmann::json(const Scene&, const RunOptions&)> run;
    if (c.dim == 2) {
      const NodeSet<2> nodes = build_node_set<2>(scene);
      l = nodes.min_edge_length, n_nodes = nodes.size(), linear = linear_courant_limit<2>(scene, nodes, law);
      run = sph::run_sph_solid<2>;
    } else {
      const NodeSet<3> nodes = build_node_set<3>(scene);
      l = nodes.min_edge_length, n_nodes = nodes.size(), linear = linear_courant_limit<3>(scene, nodes, law);
      run = sph::run_sph_solid<3>;
    }
    const auto b = stability::bisect(
        [&](double a) { return stability::probe(run, c.toml, c.overrides, l, a, c.steps, 20, 0.01, "stability_runs/" + c.key); },
        0.3, 4.0, 0.002);
    ASSERT_TRUE(b.probes[0].stable) << c.key << ": " << b.probes[0].message;
    ASSERT_FALSE(b.probes[1].stable) << c.key;
    auto j = stability::to_json(b);
    if (c.dim == 2) {
      EXPECT_GT(linear, b.lower * (1.0 - c.tolerance)) << c.key;
      EXPECT_LT(linear, b.upper * (1.0 + c.tolerance)) << c.key;
    } else {
      // The shipped cylinder (h = 1.0 dx) stiffens more as it bends than the estimate "omega_max
      // moves by half the root strain" allows (measured 4.0 % below alpha_lin about X), so the
      // expectation is the limit about the run's own states (trajectory_courant_limit, sampled
      // every 0.02 s to 2 s, the probes' first 2.2 bending half-periods). Upper side: the
      // bisection's first unstable Courant number cannot lie below that minimum, beyond the
      // Lanczos estimate's convergence error (0.5 %). Lower side: a probe above the minimum is
      // unstable only while dt omega(t) > 2 near its time t* and must grow by ~e^37 from round-off
      // there, so the measured limit may lie a little above the minimum; 2 % allows four times the
      // measured 0.5 %.
      const NodeSet<3> nodes = build_node_set<3>(scene);
      const auto along = trajectory_courant_limit<3>(scene, nodes, law, 2.0, 0.02);
      std::printf("%s: limit [%.4f, %.4f], linearised about X %.4f, smallest along the run %.4f at t = %.2f s\n",
                  c.key.c_str(), b.lower, b.upper, linear, along.first, along.second);
      EXPECT_LT(along.first, b.upper * 1.005) << c.key;
      EXPECT_GT(along.first, b.lower * (1.0 - c.tolerance)) << c.key;
      j["courant_linear_along_run"] = along.first;
      j["courant_linear_along_run_time_s"] = along.second;
    }
    j["solver"] = "sph";
    j["dimension"] = c.dim;
    j["case"] = scene.name;
    j["spacing_m"] = scene.spacing;
    j["n_nodes"] = n_nodes;
    j["min_edge_m"] = l;
    j["courant_linear"] = linear;
    j["steps_per_probe"] = c.steps;
    j["energy_bound_rel"] = 0.01;
    stability::record_result("courant_sweep.json", c.key, j);
  }
}

// Plasticity: the Taylor bar at R/2.5 (J2, rigid wall, 80 us) with the state-based stable step
// of the SPH solid (sph/stable_step.h: dt = alpha beta h0 / c_L,max every step). The booked
// balance (kinetic + elastic + plastic work) closes to 3.5 % in stable runs (the kinematic wall
// removes the normal velocity of contacting nodes), so unstable = the solver's stop (det F <= 0,
// non-finite) or a balance error above 10 %, three times that. The rule follows the compressed
// impact face (c_L ~ c / stretch), so the limit in alpha must stay near the linear one of the
// finite body at the reference state (the Lanczos limit over the bulk one, 0.63 for the cantilever
// and the cylinder: courant_sweep.json), not 20x below it as with the old reference-spacing rule
// (limit 0.28 in units of l_min / c against 2.12 at X), and the default alpha must be stable with
// margin. Measured on the state rule: docs/method.md, "Time step".
TEST(StabilityCourantStudy, TaylorBarCoarseStateRuleLimitIsAboveTheDefault)
{
  const std::string toml = read_case("taylor_bar");
  const std::vector<std::string> ov = {"discretisation.spacing=0.00128"};
  const Scene scene = test_support::scene_from_toml(toml, ov);
  const NodeSet<3> nodes = build_node_set<3>(scene);
  auto f = [&](double a) {
    return stability::probe_state_rule(sph::run_sph_solid<3>, toml, ov, a, 0.1, "stability_runs/taylor_bar");
  };
  const auto b = stability::bisect(f, sph::kSphCourant, 2.0, 0.02);
  ASSERT_TRUE(b.probes[0].stable) << b.probes[0].message;  // the shipped default runs 80 us
  ASSERT_FALSE(b.probes[1].stable);
  EXPECT_GT(b.lower, 1.1 * sph::kSphCourant);  // a margin of at least 10 % at this level
  auto j = stability::to_json(b);
  j["solver"] = "sph";
  j["dimension"] = 3;
  j["case"] = scene.name;
  j["rule"] = "state-based (alpha beta h0 / c_L,max every step)";
  j["spacing_m"] = scene.spacing;
  j["n_nodes"] = nodes.size();
  j["energy_bound_rel"] = 0.1;
  j["end_time_s"] = scene.time.end;
  stability::record_result("courant_sweep.json", "sph_3d_taylor_bar_dx0.00128_state_rule", j);
}

/// First period of the 2-D cantilever (tip zero crossings 0 and 2) at spacing dx, hourglass
/// coefficient alpha, position jitter and seed; runs in out_dir. 0 when fewer than 3 crossings.
double cantilever_first_period(double dx, double alpha, double jitter, long seed, const std::string& out_dir)
{
  std::vector<std::string> ov = kCantilever;
  for (const auto& o : {std::string("time.end=1.3"), std::string("output.interval=0.005"),
                        fmt::format("sph.hourglass_coefficient={}", alpha),
                        fmt::format("initial.position_jitter={}", jitter), fmt::format("initial.seed={}", seed)})
    ov.push_back(o);
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(2, dx), ov);
  RunOptions opt;
  opt.out_dir = out_dir;
  opt.quiet = true;
  sph::run_sph_solid<2>(scene, opt);
  const auto csv = test_support::read_csv(out_dir + "/sph/history.csv");
  const auto z = stability::zero_crossings(csv.column("time_s"), csv.column("tip_displacement_x_m"));
  return z.size() >= 3 ? z[2] - z[0] : 0.0;
}

// Resolution dependence of the hourglass control's accuracy effect (alpha_hg = 1): the estimate of
// tests/verification/test_stability.cpp, |dT/T| <= alpha (h/t)^2 / 2, scales as h^2, so it must hold
// at every resolution, and the effect must at least halve per halving of dx (order >= 1; the
// estimate says 2, less the clamp's singular corner). Measured dT/T: -1.78 %, -0.51 %, -0.17 %.
TEST(StabilityHourglassStudy, AccuracyEffectShrinksWithResolution)
{
  auto first_period = [](double dx, double alpha, double jitter, long seed) {
    return cantilever_first_period(dx, alpha, jitter, seed, "hourglass_study");
  };
  nlohmann::json out;
  double previous = 0.0;
  for (double dx : {0.05, 0.025, 0.0125}) {
    const double T0 = first_period(dx, 0.0, 0.0, 1), T1 = first_period(dx, 1.0, 0.0, 1);
    ASSERT_GT(T0, 0.0);
    const double change = (T1 - T0) / T0, h = 1.3 * dx, bound = 0.5 * (h / 0.2) * (h / 0.2);
    EXPECT_LT(std::abs(change), bound) << "dx " << dx;
    if (previous != 0.0) {
      EXPECT_LT(std::abs(change), 0.5 * std::abs(previous)) << "dx " << dx;
    }
    previous = change;
    out["resolutions"].push_back({{"spacing_m", dx}, {"period_s", T0}, {"period_hourglass1_s", T1},
                                  {"period_change_rel", change}, {"bound_rel", bound}});
  }
  stability::record_result("hourglass.json", "accuracy_vs_resolution", out);
}

// Jittered clouds (initial.position_jitter = 0.1, seeds 1-3) at dx = 0.05, 0.025, 0.0125 m: the
// first-period deviation from the regular cloud does not shrink with refinement without control
// (nodal integration with corrected gradients is linearly exact for F, Eq. 16, but the force of
// Eq. 17 is its adjoint, and sum_a V_a g_b(X_a) = 0 -- the integration constraint of Chen et al.,
// IJNME 50 (2001) 435 -- holds only on symmetric stencils; tests/verification/test_stability.cpp
// measures the resulting uniform-stress residual). The jittered cloud's spurious, nearly zero-energy
// modes then relax the bending energy at every resolution. The hourglass control stiffens exactly
// those modes, so with alpha_hg = 1 the deviation (against the regular alpha_hg = 1 run) must be at
// most a third of the uncontrolled one at the finest level.
// Measured mean |dT/T|: alpha 0: 1.2 %, 3.1 %, 4.8 %; alpha 1: 0.5 %, 0.9 %, 0.7 %.
TEST(StabilityJitterStudy, HourglassControlCuresTheJitterSoftening)
{
  auto first_period = [](double dx, double alpha, double jitter, long seed) {
    return cantilever_first_period(dx, alpha, jitter, seed, "jitter_study");
  };
  nlohmann::json out;
  double finest[2] = {0.0, 0.0};
  for (double dx : {0.05, 0.025, 0.0125}) {
    nlohmann::json level = {{"spacing_m", dx}};
    for (int i = 0; i < 2; ++i) {
      const double alpha = i == 0 ? 0.0 : 1.0;
      const double T_regular = first_period(dx, alpha, 0.0, 1);
      ASSERT_GT(T_regular, 0.0);
      double mean = 0.0;
      std::vector<double> dev;
      for (long seed : {1L, 2L, 3L}) {
        const double T = first_period(dx, alpha, 0.1, seed);
        ASSERT_GT(T, 0.0);
        dev.push_back((T - T_regular) / T_regular);
        mean += std::abs(dev.back()) / 3.0;
      }
      level[fmt::format("alpha_{}", alpha)] = {{"period_regular_s", T_regular}, {"period_deviation_rel", dev},
                                               {"mean_abs_deviation_rel", mean}};
      finest[i] = mean;
    }
    out["resolutions"].push_back(level);
  }
  stability::record_result("jitter.json", "resolution_study", out);
  EXPECT_LT(finest[1], finest[0] / 3.0);
}
