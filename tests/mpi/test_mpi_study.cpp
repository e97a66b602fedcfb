// scripts/mpi_study.py and the report's MPI tables (issue 14 Must-show: the identity table in the
// report's performance section). The cylinder at its CI spacing on 1 and 2 ranks must come out
// bitwise (the owner-computes design; tests/mpi/test_sph_identity.cpp asserts the same runs field by
// field); then one history value of the 2-rank run is moved by 1e-9 of the column's largest magnitude
// and the study, reusing the runs, must report exactly that column and a relative difference of 1e-9
// (to the 3 digits a %.12e history print keeps), and the report must show it in the table. Skipped
// when Debian's python3 lacks matplotlib (the report's dependency).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "mpi_run.h"

namespace fs = std::filesystem;
using namespace sphfem::mpitest;

namespace {

const char* kPython = "/usr/bin/python3";

int sh(const std::string& cmd)
{
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + WTERMSIG(rc);
}

std::string study(const std::string& out)
{
  return fmt::format("{} {}/scripts/mpi_study.py --bin {} --cases {}/cases --out {} --only identity "
                     "--runs oscillating_cylinder --solvers sph --ranks 1,2 --mpiexec {} > {}.log 2>&1",
                     kPython, SPHFEM_SOURCE_DIR, SPHFEM_BINARY, SPHFEM_SOURCE_DIR, out, SPHFEM_MPIEXEC, out);
}

}  // namespace

TEST(MpiStudy, IdentityTableIsBitwiseAndNamesAPerturbedColumn)
{
  if (sh(fmt::format("{} -c 'import matplotlib, numpy' 2>/dev/null", kPython)) != 0)
    GTEST_SKIP() << kPython << " has no matplotlib/numpy";
  set_mpi_environment();
  const fs::path outputs = fs::current_path() / "mpi_study" / "outputs";
  fs::remove_all(outputs.parent_path());
  fs::create_directories(outputs);
  const std::string out = (outputs / "mpi").string();
  ASSERT_EQ(sh(study(out)), 0) << read_text(out + ".log");
  auto ident = nlohmann::json::parse(read_text(out + "/identity.json"));
  ASSERT_EQ(ident.at("rows").size(), 1u) << ident.dump(1);
  EXPECT_TRUE(ident["rows"][0].at("bitwise").get<bool>()) << ident.dump(1);
  EXPECT_EQ(ident["rows"][0].at("history_max_rel").get<double>(), 0.0);
  EXPECT_EQ(ident["rows"][0].at("summary_max_rel").get<double>(), 0.0);

  // Move one tip-displacement value of the 2-rank run by 1e-9 of the column's largest magnitude.
  const std::string hist = out + "/identity/oscillating_cylinder_sph_0.16_ranks2/sph/history.csv";
  Table t = read_table(hist);
  const std::size_t c = t.column("tip_displacement_x_m");
  double scale = 0.0;
  for (const auto& r : t.rows) scale = std::max(scale, std::abs(r[c]));
  ASSERT_GT(scale, 0.0);
  t.rows[t.rows.size() / 2][c] += 1e-9 * scale;
  {
    std::ofstream os(hist);
    for (std::size_t k = 0; k < t.columns.size(); ++k) os << (k ? "," : "") << t.columns[k];
    os << "\n";
    for (const auto& r : t.rows) {
      for (std::size_t k = 0; k < r.size(); ++k) os << (k ? "," : "") << fmt::format("{:.12e}", r[k]);
      os << "\n";
    }
  }
  ASSERT_EQ(sh(study(out)), 0) << read_text(out + ".log");
  ident = nlohmann::json::parse(read_text(out + "/identity.json"));
  const auto& row = ident.at("rows").at(0);
  EXPECT_FALSE(row.at("bitwise").get<bool>());
  EXPECT_EQ(row.at("differing"), nlohmann::json::array({"history:tip_displacement_x_m"})) << row.dump(1);
  // 1e-9 of the scale, printed to 13 significant digits: the difference is known to 1e-12 of the
  // scale (one unit of the 13th digit of the value and of the scale), i.e. to 3 digits of 1e-9.
  EXPECT_NEAR(row.at("history_max_rel").get<double>(), 1e-9, 2e-12);

  const std::string page = (outputs.parent_path() / "report").string();
  ASSERT_EQ(sh(fmt::format("{} {}/reports/make_report.py --outputs {} --out {} > {}.log 2>&1", kPython,
                           SPHFEM_SOURCE_DIR, outputs.string(), page, page)),
            0)
      << read_text(page + ".log");
  const std::string html = read_text(page + "/index.html");
  EXPECT_NE(html.find("MPI: the same answers on 1 to 4 ranks"), std::string::npos);
  EXPECT_NE(html.find("<td>history:tip_displacement_x_m</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>1e-09</td>"), std::string::npos);
}
