// The FE reference is a plugin opened only for --solver fem (issue 13 item 5; apps/fem_plugin.h):
// the sphfem executable has no NEEDED libdeal.II, an SPH run never maps it (the hidden diagnostic
// --debug-mapped-libraries lists /proc/self/maps at the end of the command), an FE run maps the
// plugin and deal.II, and a missing plugin is bad input (exit 2) naming where it looked.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <sys/wait.h>

namespace {

struct Result {
  int code = -1;
  std::string output;
};

/// Runs a shell command, stdout and stderr together.
Result run(const std::string& cmd)
{
  Result r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof(buf), p)) r.output += buf;
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// A two-step run of the cylinder at the coarse test spacing 0.16 m (357 nodes), listing the
/// mapped libraries.
Result coarse_two_step_run(const std::string& solver, const std::string& env = "")
{
  const std::string out = (std::filesystem::temp_directory_path() / ("sphfem_test_plugin_" + solver)).string();
  return run(fmt::format("{} \"{}\" --debug-mapped-libraries run \"{}/cases/oscillating_cylinder/case.toml\" --solver {} "
                         "--set discretisation.spacing=0.16 --max-steps 2 --quiet --out {}",
                         env, SPHFEM_BINARY, SPHFEM_SOURCE_DIR, solver, out));
}

}  // namespace

TEST(FemPlugin, ExecutableDoesNotLinkDealII)
{
  if (run("command -v readelf").code != 0) GTEST_SKIP() << "no readelf";
  const Result r = run(fmt::format("readelf -d \"{}\"", SPHFEM_BINARY));
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_NE(r.output.find("(NEEDED)"), std::string::npos) << r.output;  // the listing is the dynamic section
  EXPECT_EQ(r.output.find("libdeal"), std::string::npos) << r.output;
}

TEST(FemPlugin, CoarseSphRunMapsNoDealII)
{
  const Result r = coarse_two_step_run("sph");
  ASSERT_EQ(r.code, 0) << r.output;
  // The diagnostic works: the OpenMP runtime of the SPH solver is listed (GCC's libgomp, or LLVM's
  // libomp in the race-checker build, cmake/Sanitizers.cmake).
  EXPECT_NE(r.output.find("mapped: "), std::string::npos) << r.output;
  EXPECT_TRUE(r.output.find("libgomp") != std::string::npos || r.output.find("libomp") != std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("libdeal"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("libsphfem_fem_plugin"), std::string::npos) << r.output;
}

TEST(FemPlugin, MissingPluginIsBadInputNamingWhereItLooked)
{
  const Result r = coarse_two_step_run("fem", "SPHFEM_PLUGIN_DIR=/nonexistent/sphfem_plugins");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/sphfem_plugins/libsphfem_fem_plugin.so"), std::string::npos) << r.output;
}

#ifdef SPHFEM_HAVE_DEALII
TEST(FemPlugin, CoarseFemRunMapsThePluginAndDealII)
{
  const Result r = coarse_two_step_run("fem");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("libsphfem_fem_plugin.so"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("libdeal"), std::string::npos) << r.output;
}
#endif
