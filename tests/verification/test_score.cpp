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
#include <unistd.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

int sh(const std::string& cmd) { return WEXITSTATUS(std::system(cmd.c_str())); }

std::string slurp(const fs::path& p)
{
  std::ifstream is(p);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

nlohmann::json load(const fs::path& p) { return nlohmann::json::parse(slurp(p)); }

class ScoreCoarseCylinder : public ::testing::Test {
 protected:
  static fs::path dir;
  static void SetUpTestSuite()
  {
    // One directory per process: ctest runs each test of this suite in its own process, two at a
    // time, and a shared directory was removed by one while the other used it (a skipped test).
    dir = fs::absolute(fmt::format("score_coarse_cylinder_{}", static_cast<long>(::getpid())));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string c = fmt::format("{}/cases/oscillating_cylinder/case.toml", SPHFEM_SOURCE_DIR);
    ASSERT_EQ(sh(fmt::format("{} run {} --out {}/run --set discretisation.spacing=0.16 --quiet > {}/log 2>&1",
                             SPHFEM_BINARY, c, dir.string(), dir.string())),
              0);
    for (const char* f : {"vtp", "vtu", "csv"})
      ASSERT_EQ(sh(fmt::format("{} score --synthetic {}/run --format {} --label synthetic_{} --out {}/ext_{} >> {}/log",
                               SPHFEM_BINARY, dir.string(), f, f, dir.string(), f, dir.string())),
                0);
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
    const auto s = load(out / "score.json");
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
  const auto ours = load(dir / "run" / "metrics.json");
  ASSERT_EQ(sh(fmt::format("{} score oscillating_cylinder {} --reference {}/run --out {}/fe > /dev/null", SPHFEM_BINARY,
                           results("vtp"), dir.string(), dir.string())),
            0);
  const auto s = load(dir / "fe" / "score.json");
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& t = s["centreline"]["times"][k];
    const double mine = ours["centreline"]["times"][k]["max_distance_m"];
    EXPECT_LE(std::abs(t["max_distance_m"].get<double>() - mine), t["interpolation_floor_m"].get<double>())
        << "t = " << t["time_s"];
  }
}
#endif

/// Writes a copy of the CSV result set with `edit` applied to each data line (fields split at ',').
void edited_csv(const std::string& from, const fs::path& to,
                const std::function<bool(std::vector<std::string>&)>& edit)
{
  std::ifstream is(from);
  std::ofstream os(to);
  std::string line;
  std::getline(is, line);
  os << line << "\n";
  while (std::getline(is, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (!edit(f)) continue;
    for (std::size_t k = 0; k < f.size(); ++k) os << (k ? "," : "") << f[k];
    os << "\n";
  }
}

TEST_F(ScoreCoarseCylinder, BadOrPartialInputIsRefusedWithExit2AndWhatWasExpected)
{
  struct Bad {
    const char* name;
    std::function<bool(std::vector<std::string>&)> edit;
    const char* message;
  };
  const std::vector<Bad> cases = {
      {"nan", [](auto& f) { if (f[1] == "7" && std::stod(f[0]) > 0.7) f[3] = "nan"; return true; }, "non-finite position"},
      {"millimetres", [](auto& f) { for (int c = 2; c < 5; ++c) f[c] = fmt::format("{:.10e}", 1000 * std::stod(f[c])); return true; },
       "look like millimetres"},
      {"axis", [](auto& f) { std::swap(f[2], f[3]); return true; }, "longest extent at t = 0 is along x"},
      {"missing_time", [](auto& f) { const double t = std::stod(f[0]); return t < 0.99 || t > 1.01; }, "no frame at t = 1"},
      {"no_t0", [](auto& f) { return std::stod(f[0]) > 0; }, "expected a frame at t = 0"},
      {"short", [](auto& f) { return std::stod(f[0]) < 1.2; }, "expected frames up to the case's end time"},
  };
  for (const auto& b : cases) {
    const fs::path csv = dir / fmt::format("bad_{}.csv", b.name);
    edited_csv(results("csv"), csv, b.edit);
    const std::string err = (dir / fmt::format("bad_{}.err", b.name)).string();
    EXPECT_EQ(sh(fmt::format("{} score oscillating_cylinder {} --reference {}/run --reference-solver sph --out {}/bad > "
                             "/dev/null 2> {}",
                             SPHFEM_BINARY, csv.string(), dir.string(), dir.string(), err)),
              2)
        << b.name;
    EXPECT_NE(slurp(err).find(b.message), std::string::npos) << b.name << ": " << slurp(err);
  }
}

}  // namespace
