// Regression: the oscillating cylinder at its CI resolution (cases/oscillating_cylinder/
// tolerances.toml, [resolution] ci_spacing), run through `sphfem run` like a user would, must
// meet every tolerance of the case: energy conservation of the leap-frog scheme, second-order
// scaling of that energy error with dt, the analytic rigid motion of the top before the base wave
// arrives, and (with deal.II) the SPH-FE centreline agreement. The bounds are derived in the
// tolerances file; this test never adjusts them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include "compare/case_metrics.h"
#include "compare/compare_runs.h"
#include "compare/tolerances.h"
#include "io/atomic_file.h"

using namespace sphfem;
using namespace sphfem::compare;
namespace fs = std::filesystem;

namespace {

const std::string kCaseDir = std::string(SPHFEM_SOURCE_DIR) + "/cases/oscillating_cylinder";
const std::string kCase = kCaseDir + "/case.toml";

Tolerances tolerances() { return read_tolerances(kCaseDir + "/tolerances.toml"); }

double ci_spacing() { return *tolerances().ci_spacing; }

std::string run_dir(const std::string& name)
{
  return (fs::temp_directory_path() / ("sphfem_regression_oscillating_cylinder_" + name)).string();
}

/// `sphfem run` at the CI resolution; returns the run directory.
std::string run(const std::string& solver, const std::string& name, const std::string& extra = "")
{
  const std::string dir = run_dir(name);
  const Tolerances t = tolerances();
  const std::string cmd =
      fmt::format("\"{}\" run \"{}\" --solver {} --out \"{}\" --quiet --set discretisation.spacing={} "
                  "--set time.end={} {} > \"{}.{}.log\" 2>&1",
                  SPHFEM_BINARY, kCase, solver, dir, *t.ci_spacing, *t.ci_end_time, extra, dir, solver);
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << cmd << " (log: " << dir << "." << solver << ".log)";
  return dir;
}

/// Prints and checks every evaluated tolerance; fails on "fail" and on a metric not computed.
void expect_pass(const nlohmann::json& checks, const std::string& what)
{
  ASSERT_FALSE(checks.empty()) << what << ": no tolerance applies";
  for (const auto& c : checks) {
    const std::string st = c["status"];
    std::cout << fmt::format("[ check    ] {:<36} {:>12} {:<10} {:<7} ({})\n", c["metric"].get<std::string>(),
                             c["value"].is_null() ? "-" : fmt::format("{:.4e}", c["value"].get<double>()),
                             c["max"].is_null() ? fmt::format(">= {:.3g}", c["min"].get<double>())
                                                : fmt::format("<= {:.3g}", c["max"].get<double>()),
                             st, c["source"].get<std::string>());
    EXPECT_EQ(st, "pass") << what << ": " << c.dump();
  }
}

double energy_error(const std::string& dir, const std::string& solver)
{
  return io::read_json_or_empty(dir + "/summary.json")[solver]["energy_error_rel"].get<double>();
}

/// max over 0 < t <= t_max of |u_x(t) - v0 t| / (v0 t) for the tip (top-face axis node).
double early_tip_error(const std::string& dir, const std::string& solver, double v0, double t_max)
{
  const HistoryTable h = read_history(fmt::format("{}/{}/history.csv", dir, solver));
  const auto t = h.column("time_s"), u = h.column("tip_displacement_x_m");
  double worst = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] > 0.0 && t[k] <= t_max + 1e-12) worst = std::max(worst, std::abs(u[k] - v0 * t[k]) / (v0 * t[k]));
  return worst;
}

void check_solver(const std::string& solver)
{
  const Tolerances tol = tolerances();
  const std::string dir = run(solver, solver);
  // Energy, and (both solvers present) the SPH-FE agreement, through `sphfem compare`'s checks.
  CompareOptions o;
  o.run_dir = dir;
  o.solver = solver;
  o.reference = solver == "sph" ? "fem" : "sph";
  o.tolerances = kCaseDir + "/tolerances.toml";
  o.write = false;
  nlohmann::json m = compare_runs(o);
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& c : m["checks"])
    if (c["metric"].get<std::string>().rfind(solver + ".", 0) == 0) checks.push_back(c);
  expect_pass(checks, solver + " at the CI resolution");

  // Analytic rigid motion of the top before the base wave arrives (t <= 0.05 s < L / c_p).
  nlohmann::json scalars;
  scalars[solver + ".early_tip_error_rel"] = early_tip_error(dir, solver, 1.88, 0.05);
  // Second order in dt: the same run at half the step, i.e. half of every bound of the solver's step
  // rule: the safety factor (sph::kSphCourant 0.8, fem::kFemCourant 0.5; the cylinder's strains are
  // small, so the state-based step stays nearly constant) and, for the SPH solid, the strain increment
  // per step (sph::kSphStrainIncrement 0.01, which sets about one step in seven at h = 0.16 m: halving
  // alpha alone leaves those steps as they were, and the measured order fell to 1.2).
  const std::string half =
      run(solver, solver + "_half_dt",
          solver == "sph" ? "--set time.courant=0.4 --set time.strain_increment=0.005" : "--set time.courant=0.25");
  const double e1 = energy_error(dir, solver), e2 = energy_error(half, solver);
  scalars[solver + ".energy_error_dt_order"] = std::log2(e1 / e2);
  std::cout << fmt::format("[ info     ] {} energy error {:.4e} (default Courant), {:.4e} (half of it)\n", solver, e1, e2);
  nlohmann::json reg = nlohmann::json::array();
  for (const auto& c : evaluate(tol, scalars, "regression", ci_spacing()))
    if (c["metric"].get<std::string>().rfind(solver + ".", 0) == 0) reg.push_back(c);
  expect_pass(reg, solver + " regression quantities");
}

}  // namespace

TEST(RegressionOscillatingCylinder, SphMeetsItsTolerancesAtTheCiResolution) { check_solver("sph"); }

TEST(RegressionOscillatingCylinder, FemMeetsItsTolerancesAndAgreesWithSph)
{
#ifndef SPHFEM_HAVE_DEALII
  GTEST_SKIP() << "built without deal.II: no FE reference";
#else
  check_solver("fem");
  // Both solvers in one directory: the SPH-FE centreline agreement at the CI resolution.
  const std::string dir = run_dir("both");
  fs::remove_all(dir);
  run("sph", "both");
  run("fem", "both");
  CompareOptions o;
  o.run_dir = dir;
  o.tolerances = kCaseDir + "/tolerances.toml";
  o.require_reference = true;
  const nlohmann::json m = compare_runs(o);
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& c : m["checks"])
    if (c["metric"] == "centreline.max_rel") checks.push_back(c);
  expect_pass(checks, "SPH against FE at the CI resolution");
#endif
}
