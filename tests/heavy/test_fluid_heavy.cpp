// Long fluid studies (issue 6), kept out of `make test` (label heavy; `make test-heavy`):
//  - Poiseuille L/10 .. L/80 and Taylor-Green L/25 .. L/100: error at the finest level within 2 % of
//    the analytic solution, error falling under refinement, orders printed (fitted over the two
//    finest levels);
//  - hydrostatic column H/40 .. H/160;
//  - 2-D dam break at the default resolution: surge front against Martin & Moyce (RMS printed);
//  - 3-D dam break past a cylinder at the default resolution: runs within 15 minutes on 2 cores,
//    no particle leaves the tank or enters the cylinder.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cases/scene.h"
#include "compare/history_table.h"
#include "sph/fluid/fluid_solver.h"

using namespace sphfem;

namespace {

nlohmann::json run_case(const std::string& name, const std::vector<std::string>& sets, const std::string& out)
{
  const Scene scene = load_scene(std::string(SPHFEM_SOURCE_DIR) + "/cases/" + name + "/case.toml", sets);
  RunOptions opt;
  opt.out_dir = out;
  opt.quiet = true;
  if (scene.dimension == 2) return sph::fluid::run_sph_fluid<2>(scene, opt);
  return sph::fluid::run_sph_fluid<3>(scene, opt);
}

void print_table(const char* what, const std::vector<std::string>& level, const std::vector<double>& e)
{
  std::printf("%s\n", what);
  for (std::size_t i = 0; i < e.size(); ++i)
    std::printf("  %-8s error %.5f  order %s\n", level[i].c_str(), e[i],
                i ? std::to_string(std::log2(e[i - 1] / e[i])).c_str() : "-");
}

}  // namespace

TEST(FluidHeavy, PoiseuilleConvergence)
{
  std::vector<double> e;
  const std::vector<std::string> level = {"L/10", "L/20", "L/40", "L/80"};
  const std::vector<std::string> spacing = {"1e-4", "5e-5", "2.5e-5", "1.25e-5"};
  for (std::size_t i = 0; i < spacing.size(); ++i) {
    std::vector<std::string> sets = {"discretisation.spacing=" + spacing[i], "output.vtu=false"};
    if (i == 0) sets.push_back("domain.size=[1e-3, 1e-3, 0]");  // periodic length above 2 list radii
    e.push_back(run_case("poiseuille", sets, "heavy_po_" + std::to_string(i))["analysis"]["profile_error_max_rel"]);
  }
  print_table("poiseuille: max |v - v_exact| / v0 at t = 0.5 s", level, e);
  for (std::size_t i = 1; i < e.size(); ++i) EXPECT_LT(e[i], e[i - 1]);
  EXPECT_LT(e.back(), 0.02);                         // issue 6
  EXPECT_GT(std::log2(e[2] / e[3]), 0.7);            // first order expected (near-wall layers; measured 1.0)
}

TEST(FluidHeavy, TaylorGreenConvergence)
{
  std::vector<double> e;
  const std::vector<std::string> level = {"L/25", "L/50", "L/100"};
  const std::vector<std::string> spacing = {"0.04", "0.02", "0.01"};
  for (std::size_t i = 0; i < spacing.size(); ++i)
    e.push_back(run_case("taylor_green", {"discretisation.spacing=" + spacing[i], "output.vtu=false"},
                         "heavy_tg_" + std::to_string(i))["analysis"]["decay_rate_error_rel"]);
  print_table("taylor_green: |rate - 2 nu k^2| / (2 nu k^2)", level, e);
  for (std::size_t i = 1; i < e.size(); ++i) EXPECT_LT(e[i], e[i - 1]);
  EXPECT_LT(e.back(), 0.02);               // issue 6
  EXPECT_GT(std::log2(e[1] / e[2]), 1.5);  // second order measured
}

TEST(FluidHeavy, HydrostaticConvergence)
{
  // H/40, H/80 (the shipped spacing, also in tests/verification), H/160: both metrics of the hydrostatic case,
  // the local one (relative to rho0 g (H - y), depth >= H/4) first order from the free surface.
  const std::vector<std::string> level = {"H/40", "H/80", "H/160"};
  const std::vector<std::string> spacing = {"0.0125", "0.00625", "0.003125"};
  std::vector<double> local, global;
  for (std::size_t i = 0; i < spacing.size(); ++i) {
    const auto j = run_case("hydrostatic_column", {"discretisation.spacing=" + spacing[i], "output.vtu=false"},
                            "heavy_hs_" + std::to_string(i));
    const auto& a = j["analysis"];
    local.push_back(a["hydrostatic_error_max_rel"].get<double>());
    global.push_back(a["hydrostatic_error_global_max_rel"].get<double>());
    EXPECT_EQ(j["max_particles_outside"].get<std::size_t>(), 0u) << level[i];
  }
  print_table("hydrostatic: local max |p - rho0 g (H - y)| / (rho0 g (H - y)), depth >= H/4", level, local);
  print_table("hydrostatic: max |p - rho0 g (H - y)| / (rho0 g H), depth > 2h", level, global);
  EXPECT_LT(local.back(), 0.03);  // issue 6
  EXPECT_LT(global.back(), 0.03);
  EXPECT_LT(local[2], local[0]);  // falling under refinement
}

TEST(FluidHeavy, DamBreak2DAgainstMartinMoyce)
{
  const auto j = run_case("dam_break_2d", {"output.vtu=false"}, "heavy_db2");
  ASSERT_EQ(j["status"], "completed");
  EXPECT_EQ(j["max_particles_outside"].get<std::size_t>(), 0u);
  // RMS of Z/a against the experiment over the points before the wall impact (Z/a < 4), the SPH
  // front interpolated at the experimental times T = t sqrt(2 g / a).
  const double a = j["analysis"]["column_width_m"], g = j["analysis"]["gravity_m_s2"];
  const compare::HistoryTable h = compare::read_history("heavy_db2/sph/history.csv");
  std::vector<double> T, Z;
  for (double t : h.column("time_s")) T.push_back(t * std::sqrt(2.0 * g / a));
  for (double z : h.column("surge_front_m")) Z.push_back(z / a);
  // The experiment's table: '#' comment lines, then series_a_inch,T,Z_over_a.
  const compare::HistoryTable ref =
      compare::read_history(std::string(SPHFEM_SOURCE_DIR) + "/cases/dam_break_2d/martin_moyce_1952.csv");
  const std::vector<double> Te = ref.column("T"), Ze = ref.column("Z_over_a");
  double sum2 = 0.0;
  int n = 0;
  for (std::size_t r = 0; r < Te.size(); ++r) {
    const double te = Te[r], ze = Ze[r];
    if (ze >= 4.0 || te > T.back()) continue;
    std::size_t i = 1;
    while (i + 1 < T.size() && T[i] < te) ++i;
    const double zs = Z[i - 1] + (Z[i] - Z[i - 1]) * (te - T[i - 1]) / (T[i] - T[i - 1]);
    sum2 += (zs - ze) * (zs - ze);
    ++n;
  }
  ASSERT_GT(n, 5);
  const double rms = std::sqrt(sum2 / n);
  std::printf("dam_break_2d: RMS deviation of Z/a from Martin & Moyce (1952) over %d points: %.3f\n", n, rms);
  // Not a pass/fail accuracy bound (the experiment's release lag makes numerical fronts lead by a
  // few tenths of Z/a); this catches a front that is grossly wrong (e.g. wrong gravity or walls).
  EXPECT_LT(rms, 1.0);
}

TEST(FluidHeavy, DamBreakCylinder3DWithinFifteenMinutes)
{
  const auto t0 = std::chrono::steady_clock::now();
  const auto j = run_case("dam_break_cylinder", {"output.vtu=false"}, "heavy_dbc");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("dam_break_cylinder: %zu particles (%zu fluid), %ld steps in %.1f s, %.1f ns/particle-step, "
              "%.1f ns/fluid-particle-step\n",
              j["n_particles"].get<std::size_t>(), j["n_fluid"].get<std::size_t>(), j["n_steps"].get<long>(), wall,
              j["ns_per_particle_step"].get<double>(), j["ns_per_fluid_particle_step"].get<double>());
  EXPECT_EQ(j["status"], "completed");
  EXPECT_EQ(j["max_particles_outside"].get<std::size_t>(), 0u);
  EXPECT_LT(wall, 900.0);  // issue 6: within 15 minutes on 2 cores
}
