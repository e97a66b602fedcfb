// reports/make_report.py (issue 5): with no outputs at all every section says "not run" and the
// page is still written; with a run directory (SPH, and a copy standing in for FE) compared by
// `sphfem compare`, the page has the Fig. 6 analogue, the mid-plane figure and the conservation
// plot, and the tolerance table; a synthetic run directory (hand-written summary.json and
// metrics.json) must have its numbers in the page's tables, and a changed number must change the
// page. Skipped when Debian's python3 lacks matplotlib/numpy.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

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

void write_file(const fs::path& path, const std::string& text)
{
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

/// outputs/taylor_bar/{summary,metrics}.json written by hand: the numbers are chosen so that each
/// has a unique 4-significant-digit form (make_report.py formats numbers with ".4g").
void write_synthetic_taylor_run(const fs::path& outputs, double l2_rel, double second_value, const char* second_status)
{
  const fs::path run = outputs / "taylor_bar";
  write_file(run / "summary.json",
             R"({"sph": {"status": "completed", "spacing_m": 0.00128, "n_nodes": 1066, "wall_s": 2.25, "threads": 1,
                         "machine": "synthetic-machine"},
                 "fem": {"status": "completed", "spacing_m": 0.00128, "n_nodes": 1066, "wall_s": 18.5, "threads": 1,
                         "machine": "synthetic-machine"}})");
  write_file(run / "metrics.json",
             fmt::format(R"({{"fields": [{{"time_s": 8e-05, "field": "displacement", "l2_rel": {}, "linf_rel": 0.04567891,
                                           "linf_node_id": 731, "linf_reference_position_m": [0.0032, 0.0, 0.0]}}],
                              "taylor_bar": {{"sph": {{"final_length_m": 0.02174321, "impact_radius_m": 0.006938123,
                                                       "max_equivalent_plastic_strain": 2.479123}},
                                              "fem": {{"final_length_m": 0.02156087, "impact_radius_m": 0.007112345,
                                                       "max_equivalent_plastic_strain": 2.960456}}}},
                              "checks": [{{"metric": "synthetic.passing_metric", "value": 0.003141593, "max": 0.005,
                                          "status": "pass", "source": "hand-written bound A"}},
                                         {{"metric": "synthetic.second_metric", "value": {}, "max": 0.01,
                                          "status": "{}", "source": "hand-written bound B"}}]}})",
                         l2_rel, second_value, second_status));
}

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

TEST(CompareReport, CoarseShortCylinderRunGivesFiguresAndChecks)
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
  // The centreline table carries this run's numbers (metrics.json of `sphfem compare`, ".4g").
  nlohmann::json m;
  std::ifstream(run / "metrics.json") >> m;
  int rows = 0;
  for (const auto& t : m["centreline"]["times"]) {
    if (!t.contains("max_rel_length")) continue;
    const std::string cell = fmt::format("<td>{:.4g}</td>", t["max_distance_m"].get<double>());
    EXPECT_NE(page.find(cell), std::string::npos) << cell;
    ++rows;
  }
  EXPECT_EQ(rows, 3);  // --times 0.05,0.1,0.15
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

// The time-to-solution fronts (issue 13 item 4): `sphfem bench --time-to-solution` on a coarse,
// short study (the cylinder at 0.16 and 0.08 m to 0.1 s: the level override is the test's subject)
// writes time_to_solution.json, and the report's figure and caption are built from it: every run's
// steps and wall time appear in the caption, and a changed step count in the JSON changes the page.
TEST(CompareReport, CoarseShortTimeToSolutionJsonGivesTheFrontFigure)
{
  if (!have_matplotlib()) GTEST_SKIP() << kPython << " has no matplotlib/numpy";
  const fs::path dir = fs::temp_directory_path() / "sphfem_test_report_tts";
  fs::remove_all(dir);
  const fs::path bench = dir / "outputs" / "bench";
  fs::create_directories(dir);
  ASSERT_EQ(sh(fmt::format("\"{0}\" bench --time-to-solution --study \"{1}/cases/oscillating_cylinder/case.toml:0.16:2\" "
                           "--set time.end=0.1 --set output.interval=0.05 --solvers sph,fem --threads 1 --out {2} > {3}/tts.log 2>&1",
                           SPHFEM_BINARY, SPHFEM_SOURCE_DIR, bench.string(), dir.string())),
            0)
      << slurp((dir / "tts.log").string());
  nlohmann::json tts;
  std::ifstream(bench / "time_to_solution.json") >> tts;
  ASSERT_EQ(tts["cases"].size(), 1u);
  const auto& runs = tts["cases"][0]["runs"];
  ASSERT_GE(runs.size(), 2u);  // SPH at both levels (and FE where the plugin is built)
  for (const auto& r : runs) {
    // 0.1 s in whole steps: the step count times the mean step is the end time.
    EXPECT_NEAR(r["n_steps"].get<double>() * r["dt_mean_s"].get<double>(), 0.1, 1e-12);
    EXPECT_LE(r["dt_min_s"].get<double>(), r["dt_max_s"].get<double>());
    if (!r["is_reference"].get<bool>()) {
      EXPECT_TRUE(r["errors"].contains("tip_history.max_rel")) << r.dump();
    }
  }
  auto report = [&] {
    EXPECT_EQ(sh(fmt::format("{} {}/reports/make_report.py --outputs {} --out {} > {}/log 2>&1", kPython,
                             SPHFEM_SOURCE_DIR, (dir / "outputs").string(), (dir / "out").string(), dir.string())),
              0)
        << slurp((dir / "log").string());
    return slurp((dir / "out" / "index.html").string());
  };
  const std::string page = report();
  EXPECT_TRUE(fs::exists(dir / "out" / "figures" / "time_to_solution_oscillating_cylinder.png"));
  EXPECT_NE(page.find("time_to_solution_oscillating_cylinder.png"), std::string::npos);
  for (const auto& r : runs) {
    const std::string label = fmt::format("{} h = {:g} m: {:.3g} s, {} steps",
                                          r["solver"] == "sph" ? "TL-SPH solid" : "FE reference",
                                          r["spacing_m"].get<double>(), r["wall_s"].get<double>(),
                                          r["n_steps"].get<long>());
    EXPECT_NE(page.find(label), std::string::npos) << label;
  }
  // The figure follows the JSON: a changed step count replaces the old one in the caption.
  tts["cases"][0]["runs"][0]["n_steps"] = 987654;
  std::ofstream(bench / "time_to_solution.json") << tts.dump();
  const std::string changed = report();
  EXPECT_NE(changed.find("987654 steps"), std::string::npos);
}

// The tables follow the data: every number of the hand-written metrics.json and summary.json
// appears in the page in make_report.py's ".4g" form (e.g. 0.01234568 -> 0.01235), the failure
// count is that of the input's statuses, and new input numbers replace the old ones.
TEST(CompareReport, SyntheticMetricsNumbersAppearInTheTablesAndFollowTheInput)
{
  if (!have_matplotlib()) GTEST_SKIP() << kPython << " has no matplotlib/numpy";
  const fs::path dir = fs::temp_directory_path() / "sphfem_test_report_synthetic";
  fs::remove_all(dir);
  auto report = [&] {
    EXPECT_EQ(sh(fmt::format("{} {}/reports/make_report.py --outputs {} --out {} > {}/log 2>&1", kPython,
                             SPHFEM_SOURCE_DIR, (dir / "outputs").string(), (dir / "out").string(), dir.string())),
              0)
        << slurp((dir / "log").string());
    return slurp((dir / "out" / "index.html").string());
  };
  write_synthetic_taylor_run(dir / "outputs", 0.01234568, 0.02718282, "fail");
  const std::string page = report();
  for (const char* number : {"0.01235",                                   // field L2 rel
                             "0.04568", "731",                            // Linf rel and its node
                             "0.02174", "0.006938", "2.479",              // SPH Taylor-bar metrics
                             "0.02156", "0.007112", "2.96",               // FE
                             "0.003142", "0.02718", "0.00128", "1066"})   // checks; spacing and nodes
    EXPECT_NE(page.find(std::string("<td>") + number + "</td>"), std::string::npos) << number;
  EXPECT_NE(page.find("2 checks, <b>1 failed</b>"), std::string::npos);
  EXPECT_NE(page.find("hand-written bound B"), std::string::npos);
  EXPECT_NE(page.find("synthetic-machine"), std::string::npos);

  // A changed input changes the page: the new numbers in, the old ones out, the count follows.
  write_synthetic_taylor_run(dir / "outputs", 0.09876543, 0.004, "pass");
  const std::string changed = report();
  EXPECT_NE(changed.find("<td>0.09877</td>"), std::string::npos);
  EXPECT_EQ(changed.find("<td>0.01235</td>"), std::string::npos);
  EXPECT_NE(changed.find("<td>0.004</td>"), std::string::npos);
  EXPECT_EQ(changed.find("<td>0.02718</td>"), std::string::npos);
  EXPECT_NE(changed.find("2 checks, <b>0 failed</b>"), std::string::npos);
}

// The report escapes every cell it writes (issue 15 item 7): a solid run directory whose name (the
// case name of the page), machine and metric hold <, & and > gives a page whose tags balance (the
// names appear escaped, never as markup). Well-formed = every non-void element opened is closed in
// order (Python's html.parser, an independent reading of the page).
TEST(CompareReport, CaseNameWithMarkupCharactersIsEscapedAndThePageStaysWellFormed)
{
  if (!have_matplotlib()) GTEST_SKIP() << kPython << " has no matplotlib/numpy";
  const fs::path dir = fs::temp_directory_path() / "sphfem_test_report_escape";
  fs::remove_all(dir);
  const std::string name = "cyl <b>&amp; x <&>";  // no '/': a directory name
  const fs::path run = dir / "outputs" / name;
  write_file(run / "summary.json",
             R"({"sph": {"status": "completed <i>", "spacing_m": 0.08, "n_nodes": 2394, "wall_s": 1.5, "threads": 1,
                         "machine": "m<&>achine"}})");
  // The columns of a solid history.csv (io/solid_recorder.cpp) that the conservation figure reads.
  write_file(run / "sph" / "history.csv",
             "time_s,kinetic_J,strain_J,plastic_dissipation_J,gravity_potential_J,total_J,momentum_x_kg_m_s,"
             "momentum_y_kg_m_s,momentum_z_kg_m_s,angular_momentum_x_kg_m2_s,angular_momentum_y_kg_m2_s,"
             "angular_momentum_z_kg_m2_s,tip_displacement_x_m,tip_displacement_y_m,tip_displacement_z_m\n"
             "0,1,0,0,0,1,1,0,0,0,0,1,0,0,0\n0.01,0.5,0.5,0,0,1,0.5,0,0,0,0,0.5,0.01,0,0\n");
  write_file(run / "metrics.json",
             R"({"checks": [{"metric": "metric<&>", "value": 0.5, "max": 1.0, "status": "pass", "source": "s<&>"}]})");
  ASSERT_EQ(sh(fmt::format("{} {}/reports/make_report.py --outputs {} --out {} > {}/log 2>&1", kPython,
                           SPHFEM_SOURCE_DIR, (dir / "outputs").string(), (dir / "out").string(), dir.string())),
            0)
      << slurp((dir / "log").string());
  const std::string page = slurp((dir / "out" / "index.html").string());
  EXPECT_EQ(page.find("<b>&amp; x"), std::string::npos);  // the name never as markup
  EXPECT_NE(page.find("cyl &lt;b&gt;&amp;amp; x &lt;&amp;&gt;"), std::string::npos);
  EXPECT_NE(page.find("m&lt;&amp;&gt;achine"), std::string::npos);
  EXPECT_NE(page.find("metric&lt;&amp;&gt;"), std::string::npos);
  EXPECT_EQ(page.find("completed <i>"), std::string::npos);
  const std::string checker = R"(
import sys
from html.parser import HTMLParser
VOID = {"meta", "img", "br", "hr", "link", "input"}
class P(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.bad = [], []
    def handle_starttag(self, tag, attrs):
        if tag not in VOID:
            self.stack.append(tag)
    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.bad.append((tag, list(self.stack)))
        else:
            self.stack.pop()
p = P()
p.feed(open(sys.argv[1]).read())
p.close()
if p.bad or p.stack:
    print("unbalanced:", p.bad[:5], "left open:", p.stack)
    sys.exit(1)
)";
  write_file(dir / "check_html.py", checker);
  EXPECT_EQ(sh(fmt::format("{} {} {} > {}/check.log 2>&1", kPython, (dir / "check_html.py").string(),
                           (dir / "out" / "index.html").string(), dir.string())),
            0)
      << slurp((dir / "check.log").string());
}
