// Tools of the stability studies (issue 7 item 4): fixed-step probes, bisection of the stable
// Courant number, the linearised spectral radius of a solver's force operator, and the JSON
// results for the report (stability/<name>.json under the working directory, and under
// $SPHFEM_STABILITY_OUT when set: scripts/stability.sh points it at outputs/stability).
//
// Leap-frog (Eq. 12) on the linearised system M u'' = -K u is stable iff dt omega_max <= 2
// (omega_max^2 the largest eigenvalue of M^-1 K; e.g. Hughes, The Finite Element Method, 1987,
// Sec. 9.1). In the Courant number of Eq. (13), alpha = dt c / l_min, the linear limit is
//   alpha_lin = 2 c / (l_min omega_max).
// omega_max comes from a Lanczos iteration on S = M^-1/2 K M^-1/2 (symmetric: the forces derive
// from a potential, Eq. 11), restricted to the free degrees of freedom, with K v evaluated by
// central differences of the solver's own accelerations about the reference configuration.
#pragma once

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cases/run_control.h"
#include "cases/scene.h"
#include "common/test_scenes.h"
#include "io/atomic_file.h"
#include "sph/kernels.h"
#include "sph/stable_step.h"

namespace sphfem::stability {

/// Dilatational wave speed of Eq. (13) from the scene's moduli (both laws set mu and kappa).
inline double wave_speed(const Scene& s)
{
  return std::sqrt((s.material.bulk_modulus + 4.0 / 3.0 * s.material.shear_modulus) / s.material.density);
}

inline double youngs_modulus(const Scene& s)
{
  const double mu = s.material.shear_modulus, k = s.material.bulk_modulus;
  return 9.0 * k * mu / (3.0 * k + mu);
}

/// Overrides that make a run take exactly `n_steps` steps of dt = alpha l_min / c, with a history
/// row every `every` steps (output.interval = every dt, so the solvers keep dt unchanged).
inline std::vector<std::string> fixed_step_overrides(double dt, long n_steps, long every)
{
  return {fmt::format("time.step={:.17g}", dt), fmt::format("output.interval={:.17g}", every * dt),
          fmt::format("time.end={:.17g}", n_steps * dt), "output.vtu=false", "output.vtu_interval=0",
          "output.progress_every=1000000000"};
}

struct Probe {
  double courant = 0.0;
  bool stable = false;
  bool threw = false;          ///< InstabilityError (det F <= 0, non-finite state, 50 % energy blow-up)
  double energy_error = 0.0;   ///< energy_error_rel of the summary (when it completed)
  std::string message;
};

/// `run` is run_sph_solid<dim> or run_fem_solid<dim>; unstable = throws, or energy error above
/// `energy_bound`.
inline Probe probe(const std::function<nlohmann::json(const Scene&, const RunOptions&)>& run, const std::string& toml,
                   std::vector<std::string> overrides, double l_min, double courant, long n_steps, long every,
                   double energy_bound, const std::string& out_dir)
{
  Scene base = test_support::scene_from_toml(toml, overrides);
  const double dt = courant * l_min / wave_speed(base);
  for (auto& o : fixed_step_overrides(dt, n_steps, every)) overrides.push_back(o);
  const Scene scene = test_support::scene_from_toml(toml, overrides);
  RunOptions opt;
  opt.out_dir = out_dir;
  opt.quiet = true;
  Probe p;
  p.courant = courant;
  try {
    const auto j = run(scene, opt);
    p.energy_error = j["energy_error_rel"].get<double>();
    p.stable = p.energy_error <= energy_bound;
    if (!p.stable) p.message = fmt::format("energy error {:.3e} > {:.3e}", p.energy_error, energy_bound);
  } catch (const InstabilityError& e) {
    p.threw = true;
    p.message = e.what();
  }
  return p;
}

/// A run of the state-based stable step (docs/method.md, "Time step") at safety factor `courant`
/// (time.courant), to the case's end: unstable = throws, or energy error above `energy_bound`.
inline Probe probe_state_rule(const std::function<nlohmann::json(const Scene&, const RunOptions&)>& run,
                              const std::string& toml, std::vector<std::string> overrides, double courant,
                              double energy_bound, const std::string& out_dir)
{
  for (const std::string& o : {fmt::format("time.courant={:.17g}", courant), std::string("output.vtu=false"),
                              std::string("output.vtu_interval=0"), std::string("output.progress_every=1000000000")})
    overrides.push_back(o);
  const Scene scene = test_support::scene_from_toml(toml, overrides);
  RunOptions opt;
  opt.out_dir = out_dir;
  opt.quiet = true;
  Probe p;
  p.courant = courant;
  try {
    const auto j = run(scene, opt);
    p.energy_error = j["energy_error_rel"].get<double>();
    p.stable = p.energy_error <= energy_bound;
    if (!p.stable) p.message = fmt::format("energy error {:.3e} > {:.3e}", p.energy_error, energy_bound);
  } catch (const InstabilityError& e) {
    p.threw = true;
    p.message = e.what();
  }
  return p;
}

struct Bisection {
  double lower = 0.0, upper = 0.0;  ///< largest stable / smallest unstable Courant number probed
  std::vector<Probe> probes;
};

/// Bisection on [lo, hi] (lo stable, hi unstable: checked by the caller from probes[0..1]) until
/// (upper - lower) <= rel_tol * lower.
inline Bisection bisect(const std::function<Probe(double)>& f, double lo, double hi, double rel_tol)
{
  Bisection b;
  b.probes.push_back(f(lo));
  b.probes.push_back(f(hi));
  b.lower = lo;
  b.upper = hi;
  if (!b.probes[0].stable || b.probes[1].stable) return b;
  while (b.upper - b.lower > rel_tol * b.lower) {
    const double mid = 0.5 * (b.lower + b.upper);
    b.probes.push_back(f(mid));
    (b.probes.back().stable ? b.lower : b.upper) = mid;
  }
  return b;
}

inline nlohmann::json to_json(const Bisection& b)
{
  nlohmann::json j;
  j["courant_stable"] = b.lower;
  j["courant_unstable"] = b.upper;
  for (const auto& p : b.probes)
    j["probes"].push_back({{"courant", p.courant}, {"stable", p.stable}, {"threw", p.threw},
                           {"energy_error_rel", p.energy_error}, {"message", p.message}});
  return j;
}

/// Largest eigenvalue of the symmetric tridiagonal matrix (diagonal d, off-diagonal e) by
/// bisection on the Sturm count (Golub & Van Loan, Sec. 8.4), from the Gershgorin interval.
inline double largest_tridiagonal_eigenvalue(const std::vector<double>& d, const std::vector<double>& e)
{
  const std::size_t n = d.size();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = (i > 0 ? std::abs(e[i - 1]) : 0.0) + (i + 1 < n ? std::abs(e[i]) : 0.0);
    lo = std::min(lo, d[i] - r);
    hi = std::max(hi, d[i] + r);
  }
  auto count_below = [&](double x) {  // number of eigenvalues < x
    int c = 0;
    double q = 1.0;
    for (std::size_t i = 0; i < n; ++i) {
      q = d[i] - x - (i > 0 ? e[i - 1] * e[i - 1] / q : 0.0);
      if (q == 0.0) q = -1e-300;
      if (q < 0.0) ++c;
    }
    return c;
  };
  for (int it = 0; it < 200 && hi - lo > 1e-15 * std::max(std::abs(hi), std::abs(lo)); ++it) {
    const double mid = 0.5 * (lo + hi);
    (count_below(mid) < static_cast<int>(n) ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// Largest eigenvalue omega_max^2 of M^-1 K about the current positions (header). `x` is the
/// solver's position array, `acc` its accelerations, `evaluate()` recomputes acc from x,
/// `mass` and `fixed` (1: no degree of freedom) per node.
template <int dim, class Point>
double max_eigenvalue(std::vector<Point>& x, const std::vector<Point>& acc, const std::function<void()>& evaluate,
                      const std::vector<double>& mass, const std::vector<char>& fixed, double length_scale,
                      int iterations = 80, unsigned seed = 12345)
{
  const std::size_t n = x.size();
  const std::vector<Point> x0 = x;
  std::vector<std::size_t> free_nodes;
  for (std::size_t a = 0; a < n; ++a)
    if (!fixed[a]) free_nodes.push_back(a);
  const std::size_t m = free_nodes.size() * dim;
  using Vector = std::vector<double>;  // plain loops: Eigen's vectorised reductions trip -Wmaybe-uninitialized
  auto dot = [](const Vector& p, const Vector& q) {
    double s = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) s += p[i] * q[i];
    return s;
  };
  // S w = M^1/2 (-da/dx) M^-1/2 w by central differences.
  auto apply = [&](const Vector& w) {
    Vector u(m), ap(m), am(m), y(m);
    double umax = 1e-300;
    for (std::size_t i = 0; i < free_nodes.size(); ++i)
      for (int d = 0; d < dim; ++d) {
        u[dim * i + d] = w[dim * i + d] / std::sqrt(mass[free_nodes[i]]);
        umax = std::max(umax, std::abs(u[dim * i + d]));
      }
    const double eps = 1e-6 * length_scale / umax;
    for (int sgn : {1, -1}) {
      x = x0;
      for (std::size_t i = 0; i < free_nodes.size(); ++i)
        for (int d = 0; d < dim; ++d) x[free_nodes[i]][d] += sgn * eps * u[dim * i + d];
      evaluate();
      Vector& out = sgn > 0 ? ap : am;
      for (std::size_t i = 0; i < free_nodes.size(); ++i)
        for (int d = 0; d < dim; ++d) out[dim * i + d] = acc[free_nodes[i]][d];
    }
    for (std::size_t i = 0; i < free_nodes.size(); ++i)
      for (int d = 0; d < dim; ++d)
        y[dim * i + d] = -(ap[dim * i + d] - am[dim * i + d]) / (2.0 * eps) * std::sqrt(mass[free_nodes[i]]);
    return y;
  };
  // Lanczos with full reorthogonalisation; the largest Ritz value of the tridiagonal matrix.
  const int k_max = static_cast<int>(std::min<std::size_t>(iterations, m));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<Vector> Q;
  Vector q(m);
  for (auto& qi : q) qi = normal(rng);
  double qn = std::sqrt(dot(q, q));
  for (auto& qi : q) qi /= qn;
  std::vector<double> alpha, beta;
  for (int k = 0; k < k_max; ++k) {
    Q.push_back(q);
    Vector r = apply(q);
    alpha.push_back(dot(q, r));
    for (int pass = 0; pass < 2; ++pass)
      for (const Vector& qj : Q) {
        const double c = dot(qj, r);
        for (std::size_t i = 0; i < m; ++i) r[i] -= c * qj[i];
      }
    const double b = std::sqrt(dot(r, r));
    if (k + 1 == k_max || b < 1e-12 * std::abs(alpha.back())) break;
    beta.push_back(b);
    for (std::size_t i = 0; i < m; ++i) q[i] = r[i] / b;
  }
  x = x0;
  evaluate();
  return largest_tridiagonal_eigenvalue(alpha, beta);
}

/// Courant limit of the corrected TL-SPH force on the infinite regular lattice (the bulk), in
/// units of the lattice spacing: sph/stable_step.h (the solver's own beta uses it). A finite body
/// contains the bulk modes and its free-surface particles only add stiffer ones: alpha_crit <= alpha_bulk.
using sph::bulk_courant_limit;

/// Zero crossings of a sampled signal (linear interpolation).
inline std::vector<double> zero_crossings(const std::vector<double>& t, const std::vector<double>& u)
{
  std::vector<double> z;
  for (std::size_t i = 1; i < u.size(); ++i)
    if ((u[i - 1] > 0.0) != (u[i] > 0.0)) z.push_back(t[i - 1] + (t[i] - t[i - 1]) * u[i - 1] / (u[i - 1] - u[i]));
  return z;
}

/// Period from the first and last of the zero crossings (two per period); 0 with fewer than 3.
inline double mean_period(const std::vector<double>& t, const std::vector<double>& u)
{
  const auto z = zero_crossings(t, u);
  return z.size() >= 3 ? 2.0 * (z.back() - z.front()) / static_cast<double>(z.size() - 1) : 0.0;
}

inline double max_abs(const std::vector<double>& v)
{
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

/// Writes `entry` under `key` of stability/<file> in the working directory and, when
/// $SPHFEM_STABILITY_OUT is set, of $SPHFEM_STABILITY_OUT/<file> (read-modify-write, so several
/// tests can add their cases to one file).
inline void record_result(const std::string& file, const std::string& key, const nlohmann::json& entry)
{
  std::vector<std::string> dirs = {"stability"};
  if (const char* out = std::getenv("SPHFEM_STABILITY_OUT"); out && *out) dirs.emplace_back(out);
  for (const auto& dir : dirs) {
    io::make_directories(dir);
    const std::string path = dir + "/" + file;
    nlohmann::json j = io::read_json_or_empty(path);
    j[key] = entry;
    io::write_json_atomic(path, j);
  }
}

/// Every k-th element (for time series kept in the JSON results).
inline std::vector<double> every_kth(const std::vector<double>& v, std::size_t k)
{
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); i += std::max<std::size_t>(k, 1)) out.push_back(v[i]);
  return out;
}

}  // namespace sphfem::stability
