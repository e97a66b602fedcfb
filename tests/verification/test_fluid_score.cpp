// sphfem score on the dam break (issue 16 item 1): the surge front of a synthetic external result
// set against Martin & Moyce (1952), the data the case ships (cases/dam_break_2d/martin_moyce_1952.csv).
// Our run of dam_break_2d at a/16 (h = 9.125 mm, 512 fluid particles, seconds; the level the
// verification suite's dam-break test runs, test_fluid_verification.cpp), otherwise at the case's
// settings (frames every 0.02 s, history rows every 0.005 s). The synthetic set is our fluid
// particles, each carried with a fixed random offset e_i, |e_i,x| <= j h, j = 0.1 (sphfem score
// --synthetic: compare/score.h jitter_particles), in each accepted format. Expectations, computed
// here from our history.csv and the case's data file, not by the score:
//  * the front max_i (x_i + e_i,x) of each frame is within j h of ours, max_i x_i (our history's
//    surge_front_m at the frame times); linear interpolation in T and the RMS over the experimental
//    points are 1-Lipschitz in the largest difference, so |RMS_raw - RMS_ours,frames| <= j h / a;
//  * the half-spacing offset the score measures at t = 0 is h/2 +- j h (our fluid block's particles
//    sit at cell centres, half a spacing inside the block's face, before the jitter), and the
//    corrected RMS is then within 2 j h / a of our frames' RMS with the front moved by h/2;
//  * the score's own RMS of our history (every row) is the one computed here, to rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/score_test.h"
#include "compare/history_table.h"

namespace fs = std::filesystem;
using sphfem::test::load_json;
using sphfem::test::sh;

namespace {

constexpr double kH = 0.009125, kJitter = 0.1;
constexpr double kA = 0.146, kG = 9.81, kEnd = 0.6, kFrames = 0.02;  // cases/dam_break_2d/case.toml

/// RMS over the experiment's points with Z/a < 4 (and within the run) of Z(T) interpolated
/// linearly, T = t sqrt(2 g / a), Z = (front + shift) / a: the metric of reports/fluids.py.
double surge_rms(const std::vector<double>& t, const std::vector<double>& front, double shift, int* points = nullptr)
{
  const auto mm = sphfem::compare::read_history(std::string(SPHFEM_SOURCE_DIR) + "/cases/dam_break_2d/martin_moyce_1952.csv");
  const auto T = mm.column("T"), Z = mm.column("Z_over_a");
  const double scale = std::sqrt(2 * kG / kA);
  double s = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < T.size(); ++k) {
    if (Z[k] >= 4.0 || T[k] > t.back() * scale) continue;
    std::size_t i = 1;
    while (i + 1 < t.size() && t[i] * scale < T[k]) ++i;
    const double w = (T[k] - t[i - 1] * scale) / ((t[i] - t[i - 1]) * scale);
    const double z = ((1 - w) * front[i - 1] + w * front[i] + shift) / kA;
    s += (z - Z[k]) * (z - Z[k]);
    ++n;
  }
  if (points) *points = n;
  return std::sqrt(s / n);
}

class ScoreDamBreakA16 : public ::testing::Test {
 protected:
  static fs::path dir;
  static std::vector<double> t_all, x_all, t_frames, x_frames;
  static void SetUpTestSuite()
  {
    dir = sphfem::test::process_dir("score_dam_break");
    const std::string c = fmt::format("{}/cases/dam_break_2d/case.toml", SPHFEM_SOURCE_DIR);
    ASSERT_EQ(sh(fmt::format("{} run {} --out {}/run --set discretisation.spacing={} --quiet > {}/log 2>&1",
                             SPHFEM_BINARY, c, dir.string(), kH, dir.string())),
              0);
    for (const char* f : {"vtp", "vtu", "csv"})
      ASSERT_EQ(sh(fmt::format("{0} score --synthetic {1}/run --format {2} --jitter {3} --label synthetic_{2} --out "
                               "{1}/ext_{2} >> {1}/log",
                               SPHFEM_BINARY, dir.string(), f, kJitter)),
                0);
    const auto h = sphfem::compare::read_history((dir / "run" / "sph" / "history.csv").string());
    t_all = h.column("time_s");
    x_all = h.column("surge_front_m");
    t_frames.clear();
    x_frames.clear();
    for (std::size_t k = 0; k < t_all.size(); ++k) {
      const double m = t_all[k] / kFrames;
      if (std::abs(m - std::round(m)) < 1e-6) {
        t_frames.push_back(t_all[k]);
        x_frames.push_back(x_all[k]);
      }
    }
  }
  static std::string results(const std::string& f)
  {
    return (dir / ("ext_" + f) / (f == "csv" ? "particles.csv" : "particles.pvd")).string();
  }
};
fs::path ScoreDamBreakA16::dir;
std::vector<double> ScoreDamBreakA16::t_all, ScoreDamBreakA16::x_all, ScoreDamBreakA16::t_frames,
    ScoreDamBreakA16::x_frames;

TEST_F(ScoreDamBreakA16, SurgeFrontOfAJitteredCopyScoresLikeOursAgainstMartinMoyceInEveryFormat)
{
  ASSERT_EQ(t_frames.size(), 31u);  // 0, 0.02, ..., 0.6 s: the frames the synthetic set has
  ASSERT_NEAR(t_frames.back(), kEnd, 1e-9);
  int points = 0;
  const double ours_all = surge_rms(t_all, x_all, 0.0, &points);
  const double ours_frames = surge_rms(t_frames, x_frames, 0.0);
  const double ours_frames_shifted = surge_rms(t_frames, x_frames, 0.5 * kH);
  for (const char* f : {"vtp", "vtu", "csv"}) {
    const fs::path out = dir / fmt::format("score_{}", f);
    ASSERT_EQ(sh(fmt::format("{} score dam_break_2d {} --reference {}/run --out {} > /dev/null", SPHFEM_BINARY,
                             results(f), dir.string(), out.string())),
              0)
        << f;
    const auto sf = load_json(out / "score.json")["surge_front"];
    EXPECT_NE(sf["experiment"].get<std::string>().find("cases/dam_break_2d/martin_moyce_1952.csv"), std::string::npos);
    EXPECT_EQ(sf["points"].get<int>(), points) << f;  // the experiment's points with Z/a < 4
    EXPECT_NEAR(sf["ours_rms_Z_over_a_raw"].get<double>(), ours_all, 1e-12) << f;
    EXPECT_LE(std::abs(sf["rms_Z_over_a_raw"].get<double>() - ours_frames), kJitter * kH / kA + 1e-9) << f;
    const double offset = sf["front_offset_m"];
    EXPECT_NEAR(offset, 0.5 * kH, kJitter * kH + 1e-9) << f;
    EXPECT_LE(std::abs(sf["rms_Z_over_a"].get<double>() - ours_frames_shifted), 2 * kJitter * kH / kA + 1e-9) << f;
  }
}

TEST_F(ScoreDamBreakA16, BadOrPartialInputIsRefusedWithExit2AndWhatWasExpected)
{
  sphfem::test::expect_refused(
      dir, results("csv"),
      {
          {"nan", [](auto& f) { if (f[1] == "5" && std::stod(f[0]) > 0.3) f[3] = "nan"; return true; }, "non-finite position"},
          {"millimetres", sphfem::test::to_millimetres, "look like millimetres"},
          {"axis", [](auto& f) { std::swap(f[2], f[3]); return true; }, "longest extent at t = 0 is along x"},
          {"missing_time", [](auto& f) { const double t = std::stod(f[0]); return t < 0.19 || t > 0.25; },
           "expected frames at least every 0.02 s"},
          {"short", [](auto& f) { return std::stod(f[0]) < 0.5; }, "expected frames up to the case's end time"},
      },
      fmt::format("dam_break_2d {{csv}} --reference {}/run", dir.string()));
}

}  // namespace
