// Stability stress tests of the total-Lagrangian corrected SPH solid (issue 7 item 4), the short
// ones (seconds); the long studies are in tests/heavy/test_stability_study.cpp. Every test writes
// its numbers to stability/<study>.json (and $SPHFEM_STABILITY_OUT, see tests/common/stability_tools.h)
// for reports/stability.py.
//
//   Courant sweep   bisection on the fixed step (time.step) for the 2-D cantilever and the coarse
//                   3-D cylinder; the limit must equal the linearised prediction 2 c / (l omega_max)
//                   and lie below the bulk-lattice bound.
//   Jitter          a cantilever on a randomly perturbed cloud stays stable, conserves energy and
//                   stays within the regular run's own discretisation error.
//   Tension         a bar in strong tension: updated-Lagrangian plain SPH clumps (Swegle et al. 1995),
//                   the TL corrected form does not; in compression neither does.
//   Hourglass       the checkerboard is a zero-energy mode of the corrected force; the optional
//                   Ganzenmueller (2015) control resists it at the predicted frequency, conserves
//                   momentum, and changes the cantilever by less than its O(alpha (h/t)^2) estimate.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "cases/initial_conditions.h"
#include "common/stability_tools.h"
#include "common/test_scenes.h"
#include "sph/hourglass.h"
#include "sph/total_lagrangian.h"
#include "sph/updated_lagrangian.h"

using namespace sphfem;
using stability::Probe;

namespace {

using Solid2 = sph::TotalLagrangianSolid<2, materials::NeoHookean>;
using Solid3 = sph::TotalLagrangianSolid<3, materials::NeoHookean>;

materials::NeoHookean neo_hookean(const Scene& s)
{
  return materials::NeoHookean(s.material.shear_modulus, s.material.bulk_modulus);
}

/// The plane-strain cantilever of test_tl_conservation.cpp: 0.2 m x 1 m, base fixed, released with
/// 0.5 m/s transverse (first bending period about 1.0-1.1 s).
const std::vector<std::string> kCantilever = {"initial.velocity=[0.5, 0, 0]", "boundary.fixed=[\"base\"]"};

std::string cylinder_toml()
{
  std::ifstream is(std::string(SPHFEM_SOURCE_DIR) + "/cases/oscillating_cylinder/case.toml");
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

/// alpha_lin = 2 c / (l_min omega_max) of the TL-SPH solid about its reference configuration.
template <int dim>
double linear_courant_limit(const Scene& scene, const NodeSet<dim>& nodes)
{
  sph::TotalLagrangianSolid<dim, materials::NeoHookean> s(scene, nodes, neo_hookean(scene));
  const auto fixed = fixed_node_mask<dim>(scene, nodes);
  const double lambda = stability::max_eigenvalue<dim>(
      s.x, s.acc, [&] { s.deformation_and_stress(false); s.accelerations(); }, s.mass, fixed, nodes.min_edge_length, 150);
  return 2.0 * stability::wave_speed(scene) / (nodes.min_edge_length * std::sqrt(lambda));
}

struct Sweep {
  stability::Bisection bisection;
  double linear = 0.0, bulk = 0.0;
  nlohmann::json json;
};

/// Bisection of the Courant number of the SPH solid on `toml` + `overrides`, n_steps per probe,
/// unstable when it throws or its energy error exceeds 1 %.
template <int dim>
Sweep courant_sweep(const std::string& key, const std::string& toml, const std::vector<std::string>& overrides,
                    long n_steps)
{
  constexpr double energy_bound = 0.01;
  const Scene scene = test_support::scene_from_toml(toml, overrides);
  const NodeSet<dim> nodes = build_node_set<dim>(scene);
  Sweep sw;
  sw.linear = linear_courant_limit<dim>(scene, nodes);
  sw.bulk = stability::bulk_courant_limit<dim>(sph::parse_kernel(scene.sph.kernel), scene.sph.smoothing_ratio);
  // The bulk bound is in units of the lattice spacing; Eq. (13) uses the smallest edge.
  sw.bulk *= nodes.mean_edge_length / nodes.min_edge_length;
  auto f = [&](double alpha) {
    return stability::probe(sph::run_sph_solid<dim>, toml, overrides, nodes.min_edge_length, alpha, n_steps, 20,
                            energy_bound, "stability_runs/" + key);
  };
  sw.bisection = stability::bisect(f, 0.3, 4.0, 0.002);
  sw.json = stability::to_json(sw.bisection);
  sw.json["solver"] = "sph";
  sw.json["dimension"] = dim;
  sw.json["case"] = scene.name;
  sw.json["spacing_m"] = scene.spacing;
  sw.json["n_nodes"] = nodes.size();
  sw.json["min_edge_m"] = nodes.min_edge_length;
  sw.json["wave_speed_m_s"] = stability::wave_speed(scene);
  sw.json["steps_per_probe"] = n_steps;
  sw.json["energy_bound_rel"] = energy_bound;
  sw.json["courant_linear"] = sw.linear;
  sw.json["courant_bulk_bound"] = sw.bulk;
  sw.json["hourglass_coefficient"] = scene.sph.hourglass_coefficient;
  stability::record_result("courant_sweep.json", key, sw.json);
  return sw;
}

/// The classification stable/unstable does not depend on where in [0.5 %, 50 %] the energy
/// bound is put: every stable probe stays below 0.5 % and every unstable one threw (det F <= 0,
/// a non-finite state, or the solver's own 50 % blow-up stop).
void expect_sharp_threshold(const stability::Bisection& b)
{
  for (const Probe& p : b.probes) {
    if (p.stable)
      EXPECT_LT(p.energy_error, 5e-3) << "Courant " << p.courant;
    else
      EXPECT_TRUE(p.threw) << "Courant " << p.courant << ": " << p.message;
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Courant-number sweep

// Measured (spacing 0.05 m, 105 nodes, Wendland C2, h = 1.3 dx): limit in [1.474, 1.476],
// alpha_lin = 1.4755, bulk bound 2.29 (the free-surface particles set the limit).
TEST(StabilityCourant, SphCantilever2DLimitIsTheLinearisedLimit)
{
  const Sweep sw = courant_sweep<2>("sph_2d_cantilever_dx0.05", test_support::elastic_box_toml(2, 0.05), kCantilever,
                                    4000);
  const auto& b = sw.bisection;
  ASSERT_TRUE(b.probes[0].stable) << b.probes[0].message;  // the default Courant number 0.3
  ASSERT_FALSE(b.probes[1].stable);
  expect_sharp_threshold(b);
  // Default 0.3 with margin: the step could be tripled (a requirement, not a measurement).
  EXPECT_GT(b.lower, 3.0 * 0.3);
  // Leap-frog on the linearised system is stable iff dt omega_max <= 2. The run is nonlinear: the
  // largest strain of this case is about 2-3 %, which moves the tangent stiffness by O(strain) and
  // omega_max by half of it, so the measured limit must bracket alpha_lin to within 2 %.
  EXPECT_GT(sw.linear, b.lower * 0.98);
  EXPECT_LT(sw.linear, b.upper * 1.02);
  // Bulk-lattice bound (stability_tools.h): the body can only be stiffer than its interior.
  EXPECT_LT(b.upper, sw.bulk);
}

// Measured (spacing 0.16 m, 357 nodes, min edge 0.094 m, h = 1.0 dx as shipped): limit in
// [1.897, 1.901], alpha_lin = 1.926 (1.4 % above: the root strain moves omega_max), bulk bound 3.06.
// (With the h = 1.3 dx this test used before issue 12: [2.244, 2.251] against 2.266.)
TEST(StabilityCourant, SphCylinder3DCoarseLimitIsTheLinearisedLimit)
{
  // The case as shipped (h = 1.0 dx) at the coarse spacing the test's name gives.
  const Sweep sw = courant_sweep<3>("sph_3d_cylinder_dx0.16", cylinder_toml(), {"discretisation.spacing=0.16"},
                                    2000);
  const auto& b = sw.bisection;
  ASSERT_TRUE(b.probes[0].stable) << b.probes[0].message;
  ASSERT_FALSE(b.probes[1].stable);
  expect_sharp_threshold(b);
  EXPECT_GT(b.lower, 3.0 * 0.3);
  // The cylinder bends harder (tip deflection ~0.6 m on 3.24 m: root strain ~5 %), so omega_max
  // moves by up to ~2.5 % during the run: bracket alpha_lin to within 3 %.
  EXPECT_GT(sw.linear, b.lower * 0.97);
  EXPECT_LT(sw.linear, b.upper * 1.03);
  // (The bulk bound is reported only: the butterfly mesh is not a regular lattice, and h is set by
  // the mean edge while Eq. (13) takes the smallest, ring, edge.)
}

// The hourglass control adds stiffness: a small coefficient costs no stability, a large one does.
// On this lattice the checkerboard frequency (sph/hourglass.h) exceeds the alpha = 0 omega_max for
// alpha_hg ~ 10, and the limit must then fall below 2 c / (l omega_hg) (within the 3 % of the
// interior estimate on a 4-cell-wide beam). The controlled force is not conservative (its energy
// error at Courant 0.3 is 3 % for alpha_hg = 1 and 20 % for 10 on this coarse beam, falling, not
// growing), so here unstable means the solver's own stop only: det F <= 0, a non-finite state or
// a 50 % energy departure, which the sharp threshold above shows to be the same limit for alpha_hg = 0.
TEST(StabilityCourant, HourglassControlStiffensTheLimit)
{
  const std::string toml = test_support::elastic_box_toml(2, 0.05);
  double limit0 = 0.0;
  for (double alpha_hg : {0.0, 0.1, 10.0}) {
    std::vector<std::string> ov = kCantilever;
    ov.push_back(fmt::format("sph.hourglass_coefficient={}", alpha_hg));
    const Scene scene = test_support::scene_from_toml(toml, ov);
    const NodeSet<2> nodes = build_node_set<2>(scene);
    auto f = [&](double a) {
      return stability::probe(sph::run_sph_solid<2>, toml, ov, nodes.min_edge_length, a, 4000, 20, 0.5,
                              "stability_runs/hourglass_courant");
    };
    const auto b = stability::bisect(f, 0.3, 4.0, 0.002);
    ASSERT_TRUE(b.probes[0].stable) << "hourglass " << alpha_hg << ": " << b.probes[0].message;
    ASSERT_FALSE(b.probes[1].stable);
    auto j = stability::to_json(b);
    j["hourglass_coefficient"] = alpha_hg;
    j["solver"] = "sph";
    j["dimension"] = 2;
    j["case"] = scene.name;
    j["spacing_m"] = scene.spacing;
    j["energy_bound_rel"] = 0.5;
    const sph::Kernel<2> kernel(sph::parse_kernel(scene.sph.kernel), scene.sph.smoothing_ratio * nodes.mean_edge_length);
    const double w_hg = sph::HourglassControl<2>::checkerboard_frequency(
        kernel, nodes.mean_edge_length, alpha_hg, stability::youngs_modulus(scene), scene.material.density,
        Eigen::Vector2d(1.0, 0.0));
    const double hg_bound = w_hg > 0 ? 2.0 * stability::wave_speed(scene) / (nodes.min_edge_length * w_hg) : 0.0;
    j["courant_hourglass_bound"] = hg_bound;
    if (alpha_hg > 0.0)  // alpha_hg = 0 is the sph_2d_cantilever_dx0.05 entry
      stability::record_result("courant_sweep.json", fmt::format("sph_2d_cantilever_dx0.05_hourglass{}", alpha_hg), j);
    if (alpha_hg == 0.0) limit0 = b.lower;
    if (alpha_hg == 0.1) {
      EXPECT_GT(b.lower, 0.98 * limit0);  // omega_hg(0.1) is a third of omega_max: no effect beyond 2 %
    }
    if (alpha_hg == 10.0) {
      EXPECT_LT(b.upper, limit0);
      EXPECT_LT(b.lower, 1.03 * hg_bound);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Randomly perturbed initial positions

namespace {

struct TipRun {
  std::vector<double> t, ux;
  double energy_error = 0.0, period = 0.0, amplitude = 0.0;
  std::string status;
};

TipRun cantilever_tip(double spacing, double jitter, long seed, double end, double hourglass, const std::string& dir)
{
  std::vector<std::string> ov = kCantilever;
  for (const auto& o : {fmt::format("initial.position_jitter={}", jitter), fmt::format("initial.seed={}", seed),
                        fmt::format("time.end={}", end), std::string("output.interval=0.01"),
                        fmt::format("sph.hourglass_coefficient={}", hourglass)})
    ov.push_back(o);
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(2, spacing), ov);
  RunOptions opt;
  opt.out_dir = dir;
  opt.quiet = true;
  TipRun r;
  const auto j = sph::run_sph_solid<2>(scene, opt);
  r.status = j["status"];
  r.energy_error = j["energy_error_rel"].get<double>();
  const auto csv = test_support::read_csv(dir + "/sph/history.csv");
  r.t = csv.column("time_s");
  r.ux = csv.column("tip_displacement_x_m");
  // First period (three crossings) and the first maximum: the least mode-mixed measures.
  const auto z = stability::zero_crossings(r.t, r.ux);
  r.period = z.size() >= 3 ? z[2] - z[0] : 0.0;
  // (z[0] is the start, u(0) = 0; the first maximum lies before z[1].)
  for (std::size_t i = 0; i < r.t.size() && (z.size() < 2 || r.t[i] <= z[1]); ++i)
    r.amplitude = std::max(r.amplitude, std::abs(r.ux[i]));
  return r;
}

double max_difference(const TipRun& a, const TipRun& b, double until)
{
  double m = 0.0;
  for (std::size_t i = 0; i < std::min(a.t.size(), b.t.size()) && a.t[i] <= until; ++i)
    m = std::max(m, std::abs(a.ux[i] - b.ux[i]));
  return m;
}

}  // namespace

// The corrected gradients are exact for linear fields on any cloud, so a jittered cloud changes
// the solution only through the truncation error, which on the regular lattice is second order and
// on an irregular one first order: the deviation is a discretisation error of the same size as the
// regular run's own. Bound: the regular run's error estimate |q(2 dx) - q(dx)| for the first period
// T and first maximum A, and over the first period the tip history within the phase + amplitude
// error it implies, A (2 pi eps_T + eps_A).
// Measured (dx = 0.025, jitter 0.1, seeds 1 and 2): T = 1.044, 1.077 s against 1.025 s (2dx: 1.124 s).
TEST(StabilityJitter, JitteredCantileverStaysWithinTheDiscretisationError)
{
  const double dx = 0.025, end = 2.5;
  const TipRun regular = cantilever_tip(dx, 0.0, 1, end, 0.0, "jitter/regular");
  const TipRun coarse = cantilever_tip(2 * dx, 0.0, 1, end, 0.0, "jitter/coarse");
  const double eps_T = std::abs(coarse.period - regular.period) / regular.period;
  const double eps_A = std::abs(coarse.amplitude - regular.amplitude) / regular.amplitude;
  nlohmann::json out = {{"spacing_m", dx},
                        {"regular", {{"period_s", regular.period}, {"amplitude_m", regular.amplitude},
                                     {"energy_error_rel", regular.energy_error}}},
                        {"coarse_2dx", {{"period_s", coarse.period}, {"amplitude_m", coarse.amplitude}}},
                        {"eps_period", eps_T},
                        {"eps_amplitude", eps_A},
                        {"time_s", stability::every_kth(regular.t, 2)},
                        {"regular_tip_x_m", stability::every_kth(regular.ux, 2)}};
  ASSERT_GT(regular.period, 0.0);
  ASSERT_GT(coarse.period, 0.0);
  for (long seed : {1L, 2L}) {
    const double jitter = 0.1;
    const TipRun j = cantilever_tip(dx, jitter, seed, end, 0.0, fmt::format("jitter/seed{}", seed));
    EXPECT_EQ(j.status, "completed");
    EXPECT_LT(j.energy_error, 5e-3);  // the issue-2 bound of the regular cantilever (0.5 % over 10 periods)
    const double dT = std::abs(j.period - regular.period) / regular.period;
    const double dev = max_difference(j, regular, regular.period) / regular.amplitude;
    const double bound = 2.0 * M_PI * eps_T + eps_A;
    EXPECT_LT(dT, eps_T) << "seed " << seed;
    EXPECT_LT(dev, bound) << "seed " << seed;
    out["jittered"].push_back({{"jitter", jitter}, {"seed", seed}, {"period_s", j.period},
                               {"amplitude_m", j.amplitude}, {"energy_error_rel", j.energy_error},
                               {"period_deviation_rel", dT}, {"tip_deviation_first_period_rel", dev},
                               {"tip_deviation_bound_rel", bound},
                               {"tip_x_m", stability::every_kth(j.ux, 2)}});
  }
  stability::record_result("jitter.json", "cantilever_2d", out);
}

// ---------------------------------------------------------------------------------------------
// Bar in strong tension: updated-Lagrangian plain SPH against total-Lagrangian corrected SPH

namespace {

template <class Points>
double min_distance(const Points& x)
{
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < x.size(); ++a)
    for (std::size_t b = a + 1; b < x.size(); ++b) d = std::min(d, (x[a] - x[b]).norm());
  return d;
}

/// Smallest singular value over the particles: sqrt of the smaller eigenvalue of C = F^T F.
double min_singular_value(const std::vector<Eigen::Matrix2d>& F)
{
  double s = std::numeric_limits<double>::infinity();
  for (const auto& f : F) {
    const Eigen::Matrix2d C = f.transpose() * f;
    const double m = 0.5 * C.trace(), d = std::sqrt(std::max(0.0, m * m - C.determinant()));
    s = std::min(s, std::sqrt(std::max(0.0, m - d)));
  }
  return s;
}

struct TensionResult {
  double time = 0.0, tl_ratio = 0.0, ul_ratio = 0.0, tl_affine = 0.0, ul_affine = 0.0;
  double tl_stress_spread = 0.0, ul_stress_spread = 0.0, mean_stress = 0.0, strain = 0.0;
  double ul_momentum_drift = 0.0;
  nlohmann::json series;
};

/// The 0.2 m x 1 m bar, free, with v_y = rate (y - 0.5) (plus a 1 mm/s seeded random field that
/// seeds the instability identically in both solvers), run for `end` seconds side by side.
TensionResult stretch_bar(double rate, double end, const std::string& kernel)
{
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(2, 0.02),
                                                    {"sph.kernel=\"" + kernel + "\"", "initial.random_velocity=1e-3"});
  const NodeSet<2> nodes = build_node_set<2>(scene);
  Solid2 tl(scene, nodes, neo_hookean(scene));
  sph::UpdatedLagrangianSolid<2> ul(scene, nodes, neo_hookean(scene));
  for (std::size_t a = 0; a < nodes.size(); ++a) {
    const Eigen::Vector2d v(0.0, rate * (nodes.X[a][1] - 0.5));
    tl.v[a] += v;
    ul.v[a] += v;
  }
  tl.deformation_and_stress(false);
  tl.accelerations();
  // One step for both: the smaller of the TL solid's state-based step and the UL solver's
  // reference-spacing rule (plain SPH keeps Eq. 13 with the smallest edge, updated_lagrangian.cpp).
  const double dt = std::min(tl.time_step(), ul.time_step()), dx = nodes.mean_edge_length;
  const long n = std::lround(end / dt);
  const Eigen::Vector2d p0 = ul.momentum();
  double p_scale = 0.0;
  for (std::size_t a = 0; a < nodes.size(); ++a) p_scale += ul.mass[a] * ul.v[a].norm();
  TensionResult r;
  for (long k = 1; k <= n; ++k) {
    tl.step(dt);
    ul.step(dt);
    r.ul_momentum_drift = std::max(r.ul_momentum_drift, (ul.momentum() - p0).norm() / p_scale);
    if (k % 10 == 0 || k == n) {
      r.series["time_s"].push_back(k * dt);
      r.series["tl_min_distance_ratio"].push_back(min_distance(tl.x) / dx);
      r.series["ul_min_distance_ratio"].push_back(ul.min_pair_distance() / dx);
      r.series["tl_min_singular_F"].push_back(min_singular_value(tl.F));
    }
  }
  r.time = n * dt;
  r.tl_ratio = min_distance(tl.x) / dx;
  r.ul_ratio = ul.min_pair_distance() / dx;
  r.tl_affine = min_singular_value(tl.F);
  r.ul_affine = min_singular_value(ul.F);
  // sigma_yy over the central part of the bar (|y - 0.5| < 0.1, |x - 0.1| < 0.05): its spread
  // (max - min) relative to the mean measures smoothness.
  const auto sig_tl = tl.cauchy_stress();
  double tmin = 1e300, tmax = -1e300, umin = 1e300, umax = -1e300, mean = 0.0, fyy = 0.0;
  int count = 0;
  for (std::size_t a = 0; a < nodes.size(); ++a)
    if (std::abs(nodes.X[a][1] - 0.5) < 0.1 && std::abs(nodes.X[a][0] - 0.1) < 0.05) {
      tmin = std::min(tmin, sig_tl[a](1, 1));
      tmax = std::max(tmax, sig_tl[a](1, 1));
      umin = std::min(umin, ul.sigma[a](1, 1));
      umax = std::max(umax, ul.sigma[a](1, 1));
      mean += sig_tl[a](1, 1);
      fyy += tl.F[a](1, 1);
      ++count;
    }
  r.mean_stress = mean / count;
  r.strain = fyy / count - 1.0;
  r.tl_stress_spread = (tmax - tmin) / std::abs(r.mean_stress);
  r.ul_stress_spread = (umax - umin) / std::abs(r.mean_stress);
  return r;
}

nlohmann::json to_json(const TensionResult& r, double rate, const std::string& kernel)
{
  nlohmann::json j = {{"strain_rate_1_s", rate},
                      {"kernel", kernel},
                      {"time_s", r.time},
                      {"centre_strain_yy", r.strain},
                      {"centre_mean_stress_yy_Pa", r.mean_stress},
                      {"tl_min_distance_ratio", r.tl_ratio},
                      {"ul_min_distance_ratio", r.ul_ratio},
                      {"tl_min_singular_F", r.tl_affine},
                      {"ul_min_singular_F", r.ul_affine},
                      {"tl_stress_spread_rel", r.tl_stress_spread},
                      {"ul_stress_spread_rel", r.ul_stress_spread},
                      {"ul_momentum_drift_rel", r.ul_momentum_drift},
                      {"series", r.series}};
  return j;
}

/// d^2 W / dr^2 at r by central differences of the kernel value.
double kernel_second_derivative(const sph::Kernel<2>& k, double r)
{
  const double e = 1e-4 * k.h();
  return (k.value(r + e) - 2.0 * k.value(r) + k.value(r - e)) / (e * e);
}

}  // namespace

// Swegle et al. (1995): growth when W''(r) sigma > 0 at the neighbour distance. For h = 1.3 dx the
// neighbour distance is q = 0.77 (more when stretched), where W'' > 0 for both kernels: unstable in
// tension, stable in compression. Measured (rate 30/s, t = 15 ms, centre strain 0.44, sigma_yy
// 0.43 MPa, Wendland C2): UL min distance 0.006 dx (its own F says >= 0.61 dx), TL 0.768 dx
// against min sigma(F) = 0.768; stress spread UL 2.5, TL 0.08.
TEST(StabilityTension, UpdatedLagrangianClumpsWhereTotalLagrangianStaysSmooth)
{
  for (const std::string kernel : {"wendland_c2", "cubic_spline"}) {
    const sph::Kernel<2> k(sph::parse_kernel(kernel), 1.3);
    ASSERT_GT(kernel_second_derivative(k, 1.0), 0.0) << kernel << ": W'' > 0 at r = dx (the Swegle criterion)";
    const double rate = 30.0;
    const TensionResult r = stretch_bar(rate, 0.015, kernel);
    stability::record_result("tension.json", "tension_" + kernel, to_json(r, rate, kernel));
    EXPECT_GT(r.strain, 0.3) << kernel;  // strong tension reached
    // TL: every pair is |F X_ab| >= sigma_min(F) dx for the F between the two particles; F varies
    // by a few % over one spacing here (its range over the bar is 0.77-1), so 3 % below the
    // smallest sigma_min of the particles is the affine value's tolerance.
    EXPECT_GT(r.tl_ratio, 0.97 * r.tl_affine) << kernel;
    EXPECT_GT(r.tl_ratio, 0.5) << kernel;
    // UL: clumped, far below the spacing its own continuum deformation gradient implies.
    EXPECT_LT(r.ul_ratio, 0.5) << kernel;
    EXPECT_LT(r.ul_ratio, 0.5 * r.ul_affine) << kernel;
    // Smoothness of sigma_yy in the centre: TL within 25 % of its mean (the stress wave front
    // crossing); UL changes sign (spread > 1 mean).
    EXPECT_LT(r.tl_stress_spread, 0.25) << kernel;
    EXPECT_GT(r.ul_stress_spread, 1.0) << kernel;
    // The symmetric form is pairwise antisymmetric: momentum to round-off (10^3 steps).
    EXPECT_LT(r.ul_momentum_drift, 1e-12) << kernel;
  }
}

// The control: in compression (W'' sigma < 0) the UL scheme stays affine too, so the clumping
// above is the tensile instability, not a defect of the UL implementation. Measured (rate -20/s,
// t = 15 ms, strain -0.22): UL 0.747 dx against min sigma(F) 0.750, TL 0.765 against 0.766.
TEST(StabilityTension, UpdatedLagrangianStaysAffineInCompression)
{
  const double rate = -20.0;
  const TensionResult r = stretch_bar(rate, 0.015, "wendland_c2");
  stability::record_result("tension.json", "compression_wendland_c2", to_json(r, rate, "wendland_c2"));
  EXPECT_LT(r.strain, -0.15);
  EXPECT_GT(r.ul_ratio, 0.95 * r.ul_affine);  // 5 %: F varies over a spacing, and UL F is only first-order
  EXPECT_GT(r.tl_ratio, 0.97 * r.tl_affine);
  EXPECT_LT(r.ul_momentum_drift, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Hourglass modes

namespace {

/// Free square box 0.4 m x 0.4 m at dx = 0.02 m (21 x 21 particles) with hourglass coefficient
/// `alpha`; s_a = (-1)^(i+j) the checkerboard sign.
struct CheckerboardBox {
  Scene scene;
  NodeSet<2> nodes;
  std::vector<double> sign;
  std::vector<char> interior;  ///< at least 2 kernel supports from every face (F_b = I for all neighbours)
  double dx = 0.0, total_mass = 0.0, omega_hg = 0.0;

  explicit CheckerboardBox(double alpha)
      : scene(test_support::scene_from_toml(test_support::elastic_box_toml(2, 0.02),
                                            {"geometry.size=[0.4, 0.4, 0.2]",
                                             fmt::format("sph.hourglass_coefficient={}", alpha)})),
        nodes(build_node_set<2>(scene))
  {
    dx = nodes.mean_edge_length;
    const sph::Kernel<2> kernel(sph::parse_kernel(scene.sph.kernel), scene.sph.smoothing_ratio * dx);
    const double margin = 2.0 * kernel.support();
    for (std::size_t a = 0; a < nodes.size(); ++a) {
      const long i = std::lround(nodes.X[a][0] / dx), j = std::lround(nodes.X[a][1] / dx);
      sign.push_back(((i + j) & 1) ? -1.0 : 1.0);
      const double d = std::min({nodes.X[a][0], nodes.X[a][1], 0.4 - nodes.X[a][0], 0.4 - nodes.X[a][1]});
      interior.push_back(d >= margin - 1e-12);
      total_mass += scene.material.density * nodes.volume[a];
    }
    omega_hg = sph::HourglassControl<2>::checkerboard_frequency(kernel, dx, alpha, stability::youngs_modulus(scene),
                                                                scene.material.density, Eigen::Vector2d(1.0, 0.0));
  }
};

}  // namespace

// Impose the checkerboard displacement u_a = U s_a e_x and evaluate the forces once. Interior
// particles (whose neighbours' supports are all inside the body) see F = I exactly, hence no force
// at all without control (the zero-energy mode), and with control the lattice formula of
// sph/hourglass.h, a = -omega_hg^2 U s_a e_x (U = 1e-4 dx). Measured: interior |a| 2e-11 m/s^2
// against 8.8 m/s^2 at the boundary (alpha 0); relative error 4e-8 against the formula (alpha 1).
TEST(StabilityHourglass, CheckerboardIsAZeroEnergyModeOnlyWithoutControl)
{
  nlohmann::json out;
  for (double alpha : {0.0, 1.0}) {
    CheckerboardBox box(alpha);
    Solid2 s(box.scene, box.nodes, neo_hookean(box.scene));
    const double U = 1e-4 * box.dx;
    for (std::size_t a = 0; a < box.nodes.size(); ++a) s.x[a][0] += U * box.sign[a];
    s.deformation_and_stress(false);
    s.accelerations();
    double interior_max = 0.0, boundary_max = 0.0, rel_err = 0.0;
    int n_interior = 0;
    for (std::size_t a = 0; a < box.nodes.size(); ++a) {
      if (box.interior[a]) {
        ++n_interior;
        interior_max = std::max(interior_max, s.acc[a].norm());
        if (alpha > 0) {
          const Eigen::Vector2d expected(-box.omega_hg * box.omega_hg * U * box.sign[a], 0.0);
          rel_err = std::max(rel_err, (s.acc[a] - expected).norm() / expected.norm());
        }
      } else {
        boundary_max = std::max(boundary_max, s.acc[a].norm());
      }
    }
    ASSERT_GE(n_interior, 81);  // 9 x 9 particles
    if (alpha == 0.0) {
      // Round-off only: P(F = I + O(eps)) ~ eps kappa against the boundary particles' O(U) forces.
      EXPECT_LT(interior_max, 1e-8 * boundary_max);
    } else {
      // Linearisation error: the O(U/dx) term cancels by the lattice symmetry, leaving
      // O((U/dx)^2) = 1e-8, plus round-off in the FD-free force itself.
      EXPECT_LT(rel_err, 1e-6);
    }
    out[fmt::format("alpha_{}", alpha)] = {{"interior_max_acc_m_s2", interior_max},
                                           {"boundary_max_acc_m_s2", boundary_max},
                                           {"interior_rel_error_vs_lattice_formula", rel_err},
                                           {"omega_hg_rad_s", box.omega_hg},
                                           {"displacement_m", U}};
  }
  stability::record_result("hourglass.json", "static_checkerboard", out);
}

// Dynamic probe: checkerboard velocity A s_a e_x on the free box at rest, 0.05 s (8 periods of the
// controlled mode). Modal displacement d(t) = sum m_a s_a u_a,x / sum m_a, velocity c(t) likewise.
// With control the mode is a harmonic oscillator: |d| <= A / omega_hg (its amplitude for initial
// velocity A; leakage into other modes only lowers it; 10 % for the stiffer boundary band) and its
// zero crossings give omega_hg within 5 % (the 12 of 21 boundary rows differ). Without control the
// interior is unresisted and the mode drifts: |d| grows far past the controlled bound.
// Measured: alpha 1: omega 1037 rad/s (formula 1045), max|d| 8.8e-6 m (A/omega 9.6e-6);
// alpha 0: max|d| 1.9e-4 m (20x), c(T)/A about 0.1-0.5 (the boundary band mixes it into other modes).
TEST(StabilityHourglass, ControlResistsTheCheckerboard)
{
  const double A = 0.01, T = 0.05;
  double max_d_uncontrolled = 0.0, bound_controlled = 0.0;
  nlohmann::json out;
  for (double alpha : {1.0, 0.0}) {
    CheckerboardBox box(alpha);
    Solid2 s(box.scene, box.nodes, neo_hookean(box.scene));
    for (std::size_t a = 0; a < box.nodes.size(); ++a) s.v[a] = Eigen::Vector2d(A * box.sign[a], 0.0);
    s.deformation_and_stress(false);
    s.accelerations();
    const double dt = s.time_step();
    const long n = std::lround(T / dt);
    std::vector<double> t, c, d;
    for (long k = 1; k <= n; ++k) {
      s.step(dt);
      double ck = 0.0, dk = 0.0;
      for (std::size_t a = 0; a < box.nodes.size(); ++a) {
        ck += s.mass[a] * box.sign[a] * s.v[a][0];
        dk += s.mass[a] * box.sign[a] * (s.x[a][0] - box.nodes.X[a][0]);
      }
      t.push_back(k * dt);
      c.push_back(ck / box.total_mass);
      d.push_back(dk / box.total_mass);
    }
    const double max_d = stability::max_abs(d);
    nlohmann::json j = {{"omega_hg_rad_s", box.omega_hg}, {"max_modal_displacement_m", max_d},
                        {"final_modal_velocity_rel", c.back() / A}, {"time_s", stability::every_kth(t, 5)},
                        {"modal_displacement_m", stability::every_kth(d, 5)},
                        {"modal_velocity_m_s", stability::every_kth(c, 5)}};
    if (alpha > 0.0) {
      const auto z = stability::zero_crossings(t, c);
      ASSERT_GE(z.size(), 3u);
      const double omega = M_PI * (z.size() - 1) / (z.back() - z.front());
      j["omega_measured_rad_s"] = omega;
      bound_controlled = A / box.omega_hg;
      EXPECT_NEAR(omega / box.omega_hg, 1.0, 0.05);
      EXPECT_LT(max_d, 1.1 * bound_controlled);
    } else {
      max_d_uncontrolled = max_d;
      EXPECT_GT(max_d_uncontrolled, 5.0 * bound_controlled);
    }
    out[fmt::format("alpha_{}", alpha)] = j;
  }
  out["amplitude_ratio_uncontrolled_over_controlled"] = max_d_uncontrolled / bound_controlled;
  stability::record_result("hourglass.json", "dynamic_checkerboard", out);
}

// The control force is pairwise antisymmetric and central (sph/hourglass.h): a free body keeps
// its linear and angular momentum to round-off, as without it (test_tl_conservation.cpp bound).
TEST(StabilityHourglass, ControlConservesMomentum)
{
  const std::vector<std::string> common = {"initial.random_velocity=0.5", "initial.position_jitter=0.1",
                                           "time.end=10.0", "output.interval=0.01", "sph.hourglass_coefficient=1.0"};
  {
    auto ov = common;
    ov.push_back("initial.angular_velocity=[0, 0, 2.0]");
    ov.push_back("initial.spin_centre=[0.1, 0.5, 0]");
    const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(2, 0.02), ov);
    RunOptions opt;
    opt.out_dir = "hourglass_free_2d";
    opt.quiet = true;
    opt.max_steps = 2000;
    const auto j = sph::run_sph_solid<2>(scene, opt);
    ASSERT_EQ(j["n_steps"].get<long>(), 2000);
    EXPECT_LT(j["momentum_drift_rel"].get<double>(), 1e-12);
    EXPECT_LT(j["angular_momentum_drift_rel"].get<double>(), 1e-12);
    const auto passes = j["passes"].dump();
    EXPECT_NE(passes.find("hourglass_control"), std::string::npos);
    stability::record_result("hourglass.json", "momentum_2d",
                             {{"momentum_drift_rel", j["momentum_drift_rel"]},
                              {"angular_momentum_drift_rel", j["angular_momentum_drift_rel"]}});
  }
  {
    auto ov = common;
    ov.push_back("initial.angular_velocity=[0.3, -0.2, 1.5]");
    ov.push_back("initial.spin_centre=[0.1, 0.5, 0.1]");
    const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(3, 0.05), ov);
    RunOptions opt;
    opt.out_dir = "hourglass_free_3d";
    opt.quiet = true;
    opt.max_steps = 1000;
    const auto j = sph::run_sph_solid<3>(scene, opt);
    EXPECT_LT(j["momentum_drift_rel"].get<double>(), 1e-12);
    EXPECT_LT(j["angular_momentum_drift_rel"].get<double>(), 1e-12);
    stability::record_result("hourglass.json", "momentum_3d",
                             {{"momentum_drift_rel", j["momentum_drift_rel"]},
                              {"angular_momentum_drift_rel", j["angular_momentum_drift_rel"]}});
  }
  // Off by default: no pass, so a scene without the key runs exactly the old pipeline.
  const Scene plain = test_support::scene_from_toml(test_support::elastic_box_toml(2, 0.05));
  const NodeSet<2> nodes = build_node_set<2>(plain);
  Solid2 s(plain, nodes, neo_hookean(plain));
  for (const auto& p : s.passes()) EXPECT_EQ(p.find("hourglass"), std::string::npos) << p;
}

// Accuracy: the control vanishes for affine motions; for bending (a quadratic displacement with
// curvature kappa) eps ~ kappa r^2, so the penalty energy per volume is ~ alpha E kappa^2 h^2
// against the bending energy ~ E kappa^2 t^2 / 4 averaged over the thickness t: a relative
// stiffening of order alpha (h/t)^2, and a frequency change of half that. Bound on the first period
// and the first maximum: alpha (h/t)^2 / 2 (1.3 % for alpha = 1, h = 1.3 x 0.025 m, t = 0.2 m).
// Energy: the control force is not a gradient (F_a depends on the neighbours), so K + U is not
// conserved; the penalty energy Phi (sph/hourglass.h) closes most of the gap for small alpha.
// Measured (dx = 0.025, 3 s): alpha 1: period -0.47 %, first maximum -0.2 %;
// energy error of K + U: 3.5e-5 (alpha 0), 1.0e-2 (1); of K + U + Phi: 7.3e-3 (1), 7.8e-4 (0.1).
TEST(StabilityHourglass, AccuracyEffectOnTheCantileverIsSecondOrderSmall)
{
  const double dx = 0.025, end = 2.5;
  const TipRun plain = cantilever_tip(dx, 0.0, 1, end, 0.0, "hourglass/plain");
  nlohmann::json out = {{"spacing_m", dx},
                        {"plain", {{"period_s", plain.period}, {"amplitude_m", plain.amplitude},
                                   {"energy_error_rel", plain.energy_error}}},
                        {"time_s", stability::every_kth(plain.t, 2)},
                        {"plain_tip_x_m", stability::every_kth(plain.ux, 2)}};
  const double h = 1.3 * dx, t = 0.2;
  for (double alpha : {0.1, 1.0}) {
    const TipRun r = cantilever_tip(dx, 0.0, 1, end, alpha, fmt::format("hourglass/alpha{}", alpha));
    ASSERT_EQ(r.status, "completed");
    const double dT = (r.period - plain.period) / plain.period;
    const double dA = (r.amplitude - plain.amplitude) / plain.amplitude;
    const double bound = 0.5 * alpha * (h / t) * (h / t);
    EXPECT_LT(std::abs(dT), bound) << "alpha " << alpha;
    EXPECT_LT(std::abs(dA), std::max(bound, 2e-3)) << "alpha " << alpha;  // 2e-3: the first maximum is read
                                                                          // from 0.01 s history rows
    // Energy balance including the penalty energy, by stepping the solver directly.
    std::vector<std::string> ov = kCantilever;
    ov.push_back(fmt::format("sph.hourglass_coefficient={}", alpha));
    const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(2, dx), ov);
    const NodeSet<2> nodes = build_node_set<2>(scene);
    Solid2 s(scene, nodes, neo_hookean(scene));
    const sph::Kernel<2> kernel(sph::parse_kernel(scene.sph.kernel), scene.sph.smoothing_ratio * nodes.mean_edge_length);
    const sph::HourglassControl<2> hg(nodes.X, nodes.volume, s.gradients().rows, kernel, alpha,
                                      stability::youngs_modulus(scene));
    auto energies = [&] {
      const double U = s.deformation_and_stress(false);
      double K = 0.0;
      for (std::size_t a = 0; a < s.x.size(); ++a) K += 0.5 * s.mass[a] * s.v[a].squaredNorm();
      return std::make_pair(K + U, K + U + hg.energy(nodes.X, s.gradients().rows, s.x, s.F));
    };
    const auto e0 = energies();
    s.accelerations();
    const double dt = s.time_step();
    double err_ku = 0.0, err_kuphi = 0.0;
    for (long k = 1; k * dt <= end; ++k) {
      s.step(dt);
      if (k % 50 == 0) {
        const auto e = energies();
        err_ku = std::max(err_ku, std::abs(e.first / e0.first - 1.0));
        err_kuphi = std::max(err_kuphi, std::abs(e.second / e0.second - 1.0));
      }
    }
    // The booked penalty energy must account for part of the apparent loss (else the energy
    // formula of hourglass.h would not match its force).
    EXPECT_LT(err_kuphi, err_ku) << "alpha " << alpha;
    out["controlled"].push_back({{"alpha", alpha}, {"period_s", r.period}, {"amplitude_m", r.amplitude},
                                 {"period_change_rel", dT}, {"amplitude_change_rel", dA}, {"bound_rel", bound},
                                 {"energy_error_K_U", err_ku}, {"energy_error_K_U_Phi", err_kuphi},
                                 {"tip_x_m", stability::every_kth(r.ux, 2)}});
  }
  stability::record_result("hourglass.json", "cantilever_accuracy", out);
}

// The mechanism behind the jitter deviation (tests/heavy/test_stability_study.cpp): a homogeneous
// deformation x = F X has exact F_a (Eq. 16, linear exactness) and uniform P, so the force of
// Eq. (17), T_a = P sum_b V_b g_a(X_b), vanishes only where sum_b V_b g_a(X_b) = 0. On the regular
// lattice interior that holds by symmetry (asserted: round-off); on a jittered cloud it does not
// (measured and reported, normalised by |P| V_a / dx, the size of one neighbour's contribution).
TEST(StabilityJitter, UniformStressResidualOfTheCorrectedForce)
{
  nlohmann::json out;
  for (double jitter : {0.0, 0.1, 0.3}) {
    CheckerboardBox box(0.0);
    box.scene.initial.position_jitter = jitter;
    box.nodes = build_node_set<2>(box.scene);
    Solid2 s(box.scene, box.nodes, neo_hookean(box.scene));
    Eigen::Matrix2d Fh;
    Fh << 1.01, 0.003, 0.0, 0.995;
    for (std::size_t a = 0; a < box.nodes.size(); ++a) s.x[a] = Fh * box.nodes.X[a];
    s.deformation_and_stress(false);
    s.accelerations();
    const double Pnorm = s.P[0].norm();
    double residual = 0.0, F_error = 0.0;
    for (std::size_t a = 0; a < box.nodes.size(); ++a) {
      F_error = std::max(F_error, (s.F[a] - Fh).norm());
      if (!box.interior[a]) continue;
      residual = std::max(residual, s.acc[a].norm() * s.mass[a] / (Pnorm * box.nodes.volume[a] / box.dx));
    }
    EXPECT_LT(F_error, 1e-12) << "jitter " << jitter;  // Eq. (16) is exact for affine motions on any cloud
    if (jitter == 0.0) {
      EXPECT_LT(residual, 1e-10);  // symmetric stencils: the integration constraint holds
    }
    out[fmt::format("jitter_{}", jitter)] = {{"max_F_error", F_error}, {"interior_force_residual_rel", residual}};
  }
  stability::record_result("jitter.json", "uniform_stress_residual", out);
}

// The two keys of this study: time.step replaces Eq. (13) in the shared rule (both solvers), and
// both keys reject non-physical values (CaseError: CLI exit code 2).
TEST(StabilityKeys, TimeStepOverridesEq13AndBadValuesAreRejected)
{
  const std::string toml = test_support::elastic_box_toml(2, 0.05);
  const Scene plain = test_support::scene_from_toml(toml);
  const Scene fixed = test_support::scene_from_toml(toml, {"time.step=2.5e-3"});
  const double c = stability::wave_speed(plain);
  EXPECT_DOUBLE_EQ(stable_time_step(plain, 0.05, c), 0.3 * 0.05 / c);  // Eq. (13)
  EXPECT_DOUBLE_EQ(stable_time_step(fixed, 0.05, c), 2.5e-3);          // beyond alpha = 1: a warning, no error
  EXPECT_THROW(test_support::scene_from_toml(toml, {"time.step=-1e-3"}), CaseError);
  EXPECT_THROW(test_support::scene_from_toml(toml, {"sph.hourglass_coefficient=-1"}), CaseError);
  EXPECT_EQ(plain.sph.hourglass_coefficient, 0.0);  // off by default
}
