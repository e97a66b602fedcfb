// sphfem score (issue 16 items 1-2): a synthetic external result set -- our own SPH run of the
// oscillating cylinder resampled on a jittered cell-centred cloud (sphfem score --synthetic, one per
// accepted format) -- must score within the resolution floor the score reports itself
// (compare/score.cpp, interpolation_floor_m):
//   floor(t) = e0 + h^2/2 max_s |c''(s, t)|,
// e0 the cloud's t = 0 centreline distance (its layers' centroids off the axis), h^2/8 |c''| the
// error of linear interpolation between layers and 3h^2/8 |c''| that of extrapolating the end layers
// over h/2. The cloud samples our run's deformation exactly at its points (trilinear interpolation
// of the nodal positions, which is linear along s between node layers), so against our own run
// (distance 0) it must score at most the floor, and against the FE reference its distance must
// differ from ours (sphfem compare) by at most the floor (triangle inequality). The formats are
// the same data: their scores agree to the CSV's rounding (11 significant digits). Bad or partial input is
// refused with exit 2 and a message naming what was expected.
// Coarse: h = 0.16 m (357 nodes, seconds), the override is this test's subject (a resolution at
// which the run is cheap; the floor scales with h^2).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/score_test.h"

namespace fs = std::filesystem;
using sphfem::test::load_json;
using sphfem::test::sh;

namespace {

class ScoreCoarseCylinder : public ::testing::Test {
 protected:
  static fs::path dir;
  static void SetUpTestSuite()
  {
    dir = sphfem::test::process_dir("score_coarse_cylinder");
    const std::string c = fmt::format("{}/cases/oscillating_cylinder/case.toml", SPHFEM_SOURCE_DIR);
    ASSERT_EQ(sh(fmt::format("{} run {} --out {}/run --set discretisation.spacing=0.16 --quiet > {}/log 2>&1",
                             SPHFEM_BINARY, c, dir.string(), dir.string())),
              0);
    sphfem::test::make_synthetic_sets(dir, 0.1);  // the jitter of sphfem score --synthetic's default
  }
  static std::string results(const std::string& f)
  {
    return (dir / ("ext_" + f) / (f == "csv" ? "particles.csv" : "particles.pvd")).string();
  }
};
fs::path ScoreCoarseCylinder::dir;

TEST_F(ScoreCoarseCylinder, SyntheticCloudOfOurRunScoresWithinItsFloorInEveryFormat)
{
  nlohmann::json first;
  for (const char* f : {"vtp", "vtu", "csv"}) {
    const fs::path out = dir / fmt::format("self_{}", f);
    ASSERT_EQ(sh(fmt::format("{} score oscillating_cylinder {} --reference {}/run --reference-solver sph --out {} > "
                             "/dev/null",
                             SPHFEM_BINARY, results(f), dir.string(), out.string())),
              0);
    const auto s = load_json(out / "score.json");
    ASSERT_EQ(s["centreline"]["times"].size(), 3u);  // the case's compare times 0.5, 1.0, 1.5 s
    for (const auto& t : s["centreline"]["times"])
      EXPECT_LE(t["max_distance_m"].get<double>(), t["interpolation_floor_m"].get<double>()) << f << " t = " << t["time_s"];
    double floor_max = 0.0;
    for (const auto& t : s["centreline"]["times"]) floor_max = std::max(floor_max, t["interpolation_floor_m"].get<double>());
    EXPECT_LE(s["tip_history"]["max_distance_m"].get<double>(), floor_max) << f;
    if (first.is_null()) {
      first = s;
      continue;
    }
    // Same data in another format: the CSV has 11 significant digits ({:.10e}), so coordinates up to
    // 7 m are rounded by 3.5e-10 m and a distance by at most 2 sqrt(3) 3.5e-10 = 1.2e-9 m; 5e-9 m.
    for (std::size_t k = 0; k < 3; ++k) {
      const double a = first["centreline"]["times"][k]["max_distance_m"], b = s["centreline"]["times"][k]["max_distance_m"];
      EXPECT_NEAR(a, b, 5e-9) << f;
    }
  }
}

#ifdef SPHFEM_HAVE_DEALII
TEST_F(ScoreCoarseCylinder, SyntheticCloudScoresLikeOurRunAgainstTheFeReference)
{
  const std::string c = fmt::format("{}/cases/oscillating_cylinder/case.toml", SPHFEM_SOURCE_DIR);
  ASSERT_EQ(sh(fmt::format("{} run {} --solver fem --out {}/run --set discretisation.spacing=0.16 --quiet >> {}/log 2>&1 "
                           "&& {} compare {}/run > /dev/null",
                           SPHFEM_BINARY, c, dir.string(), dir.string(), SPHFEM_BINARY, dir.string())),
            0);
  const auto ours = load_json(dir / "run" / "metrics.json");
  ASSERT_EQ(sh(fmt::format("{} score oscillating_cylinder {} --reference {}/run --out {}/fe > /dev/null", SPHFEM_BINARY,
                           results("vtp"), dir.string(), dir.string())),
            0);
  const auto s = load_json(dir / "fe" / "score.json");
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& t = s["centreline"]["times"][k];
    const double mine = ours["centreline"]["times"][k]["max_distance_m"];
    EXPECT_LE(std::abs(t["max_distance_m"].get<double>() - mine), t["interpolation_floor_m"].get<double>())
        << "t = " << t["time_s"];
  }
}
#endif

TEST_F(ScoreCoarseCylinder, BadOrPartialInputIsRefusedWithExit2AndWhatWasExpected)
{
  sphfem::test::expect_refused(
      dir, results("csv"),
      {
          {"nan", [](auto& f) { if (f[1] == "7" && std::stod(f[0]) > 0.7) f[3] = "nan"; return true; }, "non-finite position"},
          {"millimetres", sphfem::test::to_millimetres, "look like millimetres"},
          {"axis", [](auto& f) { std::swap(f[2], f[3]); return true; }, "longest extent at t = 0 is along x"},
          {"missing_time", [](auto& f) { const double t = std::stod(f[0]); return t < 0.99 || t > 1.01; }, "no frame at t = 1"},
          {"no_t0", [](auto& f) { return std::stod(f[0]) > 0; }, "expected a frame at t = 0"},
          {"short", [](auto& f) { return std::stod(f[0]) < 1.2; }, "expected frames up to the case's end time"},
      },
      fmt::format("oscillating_cylinder {{csv}} --reference {}/run --reference-solver sph", dir.string()));
}

// ---------------------------------------------------------------------------------------------
// Taylor bar (issue 16 item 1): final length, impact radius and max equivalent plastic strain of a
// synthetic cloud -- our SPH run at R/2.5 (h = 1.28 mm, the coarsest level of the case's study,
// cases/taylor_bar/README.md; 1066 particles, seconds) resampled on a cell-centred lattice of
// spacing h jittered by up to j h, j = 0.1 (sphfem score --synthetic) -- against our own run's
// metrics (sphfem compare of the same run: our nodes lie on the body's surface). The cloud samples
// our deformation exactly at its points (trilinear interpolation of our nodal positions), so what
// is left is the half-spacing offset of its outer particles, which the score adds back
// (compare/score.h); the tolerances bound what that correction can miss:
//  * final length: the top end moves rigidly up to the elastic strain sigma_y / E = 3.4e-3, so its
//    offset d_top <= (1 + j) h (lattice cut plus jitter) carries with an error of at most
//    (1 + j) h sigma_y / E; the face layer's offset d_face <= (1/2 + j) h is crushed by a true
//    stretch in (0, 1] and added back with the stretch lambda_a in (0, 1], so at most d_face
//    is missed: |L - L_ours| <= (1/2 + j) h + (1 + j) h sigma_y / E = 0.774 mm (without the
//    correction the cloud is 0.94 mm short: the bound detects it).
//  * impact radius: the rim particles sit d_rad inside the surface at t = 0 (the score's measured
//    radial offset); the score carries d_rad with the rim's hoop stretch, while the gap's true
//    radial stretch lies between 1 and that hoop stretch lambda_h = R_ours / R (a lip stretched
//    radially no more than around), so |R - R_ours| <= (lambda_h - 1) d_rad (0.29 mm here; the
//    uncorrected cloud is 0.71 mm short).
//  * max plastic strain: the cloud's values are convex combinations of our nodal values (trilinear
//    weights in [0, 1]), so its maximum cannot exceed ours.
// The same data in each format (.pvd + .vtp, the .vtu files alone with their TimeValue field,
// CSV) scores alike to the CSV's rounding (11 significant digits: 5e-9 m for lengths near 0.03 m).
class ScoreTaylorBarCoarsest : public ::testing::Test {
 protected:
  static fs::path dir;
  static constexpr double kH = 0.00128, kJitter = 0.1;
  static void SetUpTestSuite()
  {
    dir = sphfem::test::process_dir("score_taylor_bar");
    const std::string c = fmt::format("{}/cases/taylor_bar/case.toml", SPHFEM_SOURCE_DIR);
    ASSERT_EQ(sh(fmt::format("{0} run {1} --out {2}/run --set discretisation.spacing={3} --quiet > {2}/log 2>&1 && "
                             "{0} compare {2}/run >> {2}/log 2>&1",
                             SPHFEM_BINARY, c, dir.string(), kH)),
              0);
    sphfem::test::make_synthetic_sets(dir, kJitter);
  }
  /// What sphfem score is given: the .pvd (vtp), the frame files alone (vtu), the CSV.
  static std::string results(const std::string& f)
  {
    if (f == "csv") return (dir / "ext_csv" / "particles.csv").string();
    if (f == "vtp") return (dir / "ext_vtp" / "particles.pvd").string();
    std::string files;
    for (const auto& e : fs::directory_iterator(dir / "ext_vtu"))
      if (e.path().extension() == ".vtu") files += " " + e.path().string();
    return files;
  }
};
fs::path ScoreTaylorBarCoarsest::dir;

TEST_F(ScoreTaylorBarCoarsest, SyntheticCloudScoresLikeOurRunWithinItsHalfSpacingBoundInEveryFormat)
{
  const auto ours = load_json(dir / "run" / "metrics.json")["scalars"];
  const double L_ours = ours["sph.final_length_m"], R_ours = ours["sph.impact_radius_m"];
  const double eps_ours = ours["sph.max_plastic_strain"];
  const double R_bar = 0.0032, sigma_y = 0.4e9, E = 117e9;  // cases/taylor_bar/case.toml
  const double tol_L = (0.5 + kJitter) * kH + (1 + kJitter) * kH * sigma_y / E;
  nlohmann::json first;
  for (const char* f : {"vtp", "vtu", "csv"}) {
    const fs::path out = dir / fmt::format("self_{}", f);
    ASSERT_EQ(sh(fmt::format("{} score taylor_bar {} --reference {}/run --reference-solver sph --out {} > /dev/null",
                             SPHFEM_BINARY, results(f), dir.string(), out.string())),
              0)
        << f;
    const auto tb = load_json(out / "score.json")["taylor_bar"];
    const double L = tb["final_length_m"], R = tb["impact_radius_m"], d_rad = tb["offsets_at_t0_m"]["radial"];
    EXPECT_NEAR(tb["time_s"].get<double>(), 80e-6, 1e-12) << f;  // the case's end time
    EXPECT_LE(std::abs(L - L_ours), tol_L) << f << ": L = " << L << ", ours " << L_ours;
    EXPECT_GT(d_rad, 0.0) << f;
    EXPECT_LE(std::abs(R - R_ours), (R_ours / R_bar - 1.0) * d_rad) << f << ": R = " << R << ", ours " << R_ours;
    EXPECT_LE(tb["max_equivalent_plastic_strain"].get<double>(), eps_ours * (1 + 1e-12)) << f;
    if (first.is_null()) {
      first = tb;
      continue;
    }
    EXPECT_NEAR(L, first["final_length_m"].get<double>(), 5e-9) << f;
    EXPECT_NEAR(R, first["impact_radius_m"].get<double>(), 5e-9) << f;
  }
}

TEST_F(ScoreTaylorBarCoarsest, BadOrPartialInputIsRefusedWithExit2AndWhatWasExpected)
{
  // Frames at 0, 10, ..., 80 us; the compare times are our frames nearest T/3, 2T/3, T (no
  // tolerances file for the Taylor bar): 30, 50, 80 us.
  sphfem::test::expect_refused(
      dir, results("csv"),
      {
          {"nan", [](auto& f) { if (f[1] == "3" && std::stod(f[0]) > 7e-5) f[2] = "nan"; return true; }, "non-finite position"},
          {"millimetres", sphfem::test::to_millimetres, "look like millimetres"},
          {"axis", [](auto& f) { std::swap(f[3], f[4]); return true; }, "longest extent at t = 0 is along z"},
          {"missing_time", [](auto& f) { return std::abs(std::stod(f[0]) - 5e-5) > 1e-9; }, "no frame at t = 5e-05"},
          {"short", [](auto& f) { return std::stod(f[0]) < 7.5e-5; }, "expected frames up to the case's end time"},
      },
      fmt::format("taylor_bar {{csv}} --reference {}/run --reference-solver sph", dir.string()));
}

}  // namespace
