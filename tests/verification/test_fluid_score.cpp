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
    sphfem::test::make_synthetic_sets(dir, kJitter);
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

// The report (issue 16 item 2): the two synthetic sets placed as external result sets under
// outputs/external/<code>/dam_break_2d/ (source.toml as sphfem score --synthetic writes it), scored
// with --source as scripts/validate.sh does, must appear in the Fluids section, marked external,
// with their surge-front RMS (make_report.py's ".4g" form) beside ours, and drawn in the surge-front
// figure (its caption names them). Skipped when Debian's python3 lacks matplotlib/numpy.
TEST_F(ScoreDamBreakA16, ReportShowsTheExternalSetsBesideOursInTheFluidsSection)
{
  if (sh("/usr/bin/python3 -c 'import matplotlib, numpy' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 has no matplotlib/numpy";
  const fs::path out = dir / "report_outputs";
  fs::remove_all(out);
  fs::create_directories(out / "external");
  fs::copy(dir / "run", out / "dam_break_2d", fs::copy_options::recursive);
  std::vector<double> rms;
  for (const char* f : {"vtp", "csv"}) {
    const fs::path set = out / "external" / fmt::format("synthetic_{}", f) / "dam_break_2d";
    fs::create_directories(set.parent_path());
    fs::copy(dir / fmt::format("ext_{}", f), set, fs::copy_options::recursive);
    ASSERT_EQ(sh(fmt::format("{} score --source {}/source.toml --reference {}/dam_break_2d --out {}/score > /dev/null",
                             SPHFEM_BINARY, set.string(), out.string(), set.string())),
              0)
        << f;
    rms.push_back(load_json(set / "score" / "score.json")["surge_front"]["rms_Z_over_a"].get<double>());
  }
  ASSERT_EQ(sh(fmt::format("/usr/bin/python3 {}/reports/make_report.py --outputs {} --out {}/report > {}/report.log 2>&1",
                           SPHFEM_SOURCE_DIR, out.string(), dir.string(), dir.string())),
            0)
      << sphfem::test::slurp(dir / "report.log");
  const std::string html = sphfem::test::slurp(dir / "report" / "index.html");
  const auto fluids = html.find("<h2 id=\"fluids\"");
  ASSERT_NE(fluids, std::string::npos);
  const auto next = html.find("<h2", fluids + 1);
  const std::string section = html.substr(fluids, next == std::string::npos ? std::string::npos : next - fluids);
  EXPECT_EQ(section.find("reports/external.py failed"), std::string::npos) << section;
  for (std::size_t k = 0; k < 2; ++k) {
    const std::string code = k == 0 ? "synthetic_vtp" : "synthetic_csv";
    EXPECT_NE(section.find(code + " (external)</th>"), std::string::npos) << code << " column";
    EXPECT_NE(section.find(fmt::format("<td>{:.4g}</td>", rms[k])), std::string::npos) << code << " RMS " << rms[k];
    EXPECT_NE(section.find(fmt::format("{} (external) RMS {:.3f}", code, rms[k])), std::string::npos)
        << code << " in the surge-front caption";
  }
  EXPECT_TRUE(fs::exists(dir / "report" / "figures" / "fluid_surge_front.png"));
}

}  // namespace
