// reports/make_report.py (issue 5): with no outputs at all every section says "not run" and the
// page is still written; with a run directory (SPH, and a copy standing in for FE) compared by
// `sphfem compare`, the page has the Fig. 6 analogue, the mid-plane figure and the conservation
// plot, and the tolerance table. Skipped when Debian's python3 lacks matplotlib/numpy.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

namespace fs = std::filesystem;

namespace {

const char* kPython = "/usr/bin/python3";

bool have_matplotlib()
{
  return std::system(fmt::format("{} -c 'import matplotlib, numpy' > /dev/null 2>&1", kPython).c_str()) == 0;
}

std::string slurp(const std::string& path)
{
  std::ifstream is(path);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

}  // namespace

TEST(CompareReport, EmptyOutputsGiveNotRunSections)
{
  if (!have_matplotlib()) GTEST_SKIP() << kPython << " has no matplotlib/numpy";
  const fs::path dir = fs::temp_directory_path() / "sphfem_test_report_empty";
  fs::remove_all(dir);
  fs::create_directories(dir / "outputs");
  ASSERT_EQ(sh(fmt::format("{} {}/reports/make_report.py --outputs {} --out {} > {}/log 2>&1", kPython,
                           SPHFEM_SOURCE_DIR, (dir / "outputs").string(), (dir / "out").string(), dir.string())),
            0)
      << slurp((dir / "log").string());
  const std::string page = slurp((dir / "out" / "index.html").string());
  EXPECT_NE(page.find("not run"), std::string::npos);
  EXPECT_NE(page.find("Taylor impact bar"), std::string::npos);
  EXPECT_NE(page.find("Convergence"), std::string::npos);
}

TEST(CompareReport, RunDirectoryGivesFiguresAndChecks)
{
  if (!have_matplotlib()) GTEST_SKIP() << kPython << " has no matplotlib/numpy";
  const fs::path dir = fs::temp_directory_path() / "sphfem_test_report_run";
  fs::remove_all(dir);
  const fs::path run = dir / "outputs" / "oscillating_cylinder";
  const std::string base = fmt::format("\"{}\" run \"{}/cases/oscillating_cylinder/case.toml\" --quiet "
                                       "--set discretisation.spacing=0.16 --set time.end=0.15 --set output.interval=0.05",
                                       SPHFEM_BINARY, SPHFEM_SOURCE_DIR);
  ASSERT_EQ(sh(fmt::format("{} --out {} > /dev/null", base, run.string())), 0);
  // A second SPH run (half the time step) stands in for the FE reference: same nodes, frames, schema.
  const fs::path other = dir / "other";
  ASSERT_EQ(sh(fmt::format("{} --set time.courant=0.15 --out {} > /dev/null", base, other.string())), 0);
  const fs::path fem_frames = run / "fem" / "frames";
  fs::create_directories(fem_frames);
  ASSERT_EQ(sh(fmt::format("cd {0}/sph/frames && for f in sph_*.vtu; do cp $f {1}/fem_${{f#sph_}}; done && "
                           "sed 's/sph_/fem_/g' sph.pvd > {1}/fem.pvd",
                           other.string(), fem_frames.string())),
            0);
  fs::copy_file(other / "sph" / "history.csv", run / "fem" / "history.csv");
  ASSERT_EQ(sh(fmt::format("\"{}\" compare {} --times 0.05,0.1,0.15 > /dev/null", SPHFEM_BINARY, run.string())), 0);
  ASSERT_EQ(sh(fmt::format("{} {}/reports/make_report.py --outputs {} --out {} > {}/log 2>&1", kPython,
                           SPHFEM_SOURCE_DIR, (dir / "outputs").string(), (dir / "out").string(), dir.string())),
            0)
      << slurp((dir / "log").string());
  const std::string page = slurp((dir / "out" / "index.html").string());
  for (const char* png : {"oscillating_cylinder_fig6_centrelines.png", "oscillating_cylinder_conservation.png",
                          "oscillating_cylinder_midplane_vm.png", "oscillating_cylinder_tip_history.png"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / "figures" / png)) << png;
    EXPECT_NE(page.find(png), std::string::npos) << png;
  }
  EXPECT_NE(page.find("sph.energy_error_rel"), std::string::npos);
  EXPECT_NE(page.find("machine / compiler"), std::string::npos);
}

// The performance section (issue 7): sphfem bench's JSON becomes the run-time and memory figure.
TEST(CompareReport, BenchJsonGivesThePerformanceFigure)
{
  if (!have_matplotlib()) GTEST_SKIP() << kPython << " has no matplotlib/numpy";
  const fs::path dir = fs::temp_directory_path() / "sphfem_test_report_bench";
  fs::remove_all(dir);
  ASSERT_EQ(sh(fmt::format("\"{}\" bench --solvers sph --case \"{}/cases/oscillating_cylinder/case.toml\" "
                           "--spacings 0.16,0.12 --threads 1 --steps 3 --repeat 1 --out {} > /dev/null",
                           SPHFEM_BINARY, SPHFEM_SOURCE_DIR, (dir / "outputs" / "bench").string())),
            0);
  ASSERT_EQ(sh(fmt::format("{} {}/reports/make_report.py --outputs {} --out {} > {}/log 2>&1", kPython,
                           SPHFEM_SOURCE_DIR, (dir / "outputs").string(), (dir / "out").string(), dir.string())),
            0)
      << slurp((dir / "log").string());
  const std::string page = slurp((dir / "out" / "index.html").string());
  EXPECT_TRUE(fs::exists(dir / "out" / "figures" / "performance_bench.png"));
  EXPECT_NE(page.find("performance_bench.png"), std::string::npos);
  EXPECT_NE(page.find("TL-SPH solid h = 0.12 m, 1 thr:"), std::string::npos);  // the caption's numbers
}
