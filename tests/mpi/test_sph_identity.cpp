// The TL-SPH solid on 1 to 4 MPI ranks gives the one-rank answers (issue 14 item 4).
//
// Each rank computes its owned rows with the serial per-particle code in the fixed neighbour order
// and receives the halo values it reads (sph/total_lagrangian.cpp, parallel/halo.h), so every
// particle's x, v, F and history, hence every output computed from them on rank 0, is bitwise the
// serial run's: the tip history, the final metrics and the VTU frames are compared for equality.
//
// One figure is not: the plastic dissipation is accumulated per rank and summed across ranks at the
// outputs, a floating-point sum in another order (and with it the total energy and the energy
// errors). Its tolerance comes from the serial code itself: a run with the impact velocity moved by
// one ulp (227 -> 227.00000000000003 m/s) shows how far a rounding-level change moves each of these
// figures; a partitioned run must stay within that distance of the serial run.
//
// Sizes: the cylinder at the coarse 0.16 m spacing over its whole 1.5 s, the Taylor bar at R/2.5
// (spacing 1.28 mm, the convergence study's coarsest level) over its first 10 us (impact, plastic
// front, the first VTU frame after 0), to keep five runs of each inside the test budget.
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "mpi_run.h"
#include "series_equal.h"

using namespace sphfem;
using namespace sphfem::mpitest;

namespace {

const std::set<std::string> kTimingKeys = {"wall_s",        "setup_s",       "step_s",     "step_cpu_s",
                                           "output_s",      "ns_per_node_step", "cpu_ns_per_node_step",
                                           "peak_rss_bytes", "build",         "machine",    "ranks",
                                           "mpi"};
/// Figures that contain the rank-summed plastic dissipation.
const std::set<std::string> kDissipationKeys = {"plastic_dissipation_J", "final_energy_J", "energy_error_rel",
                                                "energy_balance_error_rel"};
const std::set<std::string> kDissipationColumns = {"plastic_dissipation_J", "total_J"};

std::string dir_of(const std::string& name) { return (std::filesystem::current_path() / name).string(); }

std::string run_args(const std::string& case_file, const std::vector<std::string>& sets, const std::string& out)
{
  std::string a = "run " + case_file + " --solver sph --quiet --out " + out;
  for (const auto& s : sets) a += " --set " + s;
  return a;
}

/// Tolerances of the dissipation figures: |serial - serial with a 1-ulp perturbation|, per summary
/// key and per history column (its largest over the rows). Zero for an elastic run.
struct Tolerances {
  std::map<std::string, double> summary, column;
};

Tolerances perturbation_tolerances(const std::string& ref, const std::string& pert)
{
  Tolerances t;
  const auto a = read_summary(ref, "sph"), b = read_summary(pert, "sph");
  for (const auto& k : kDissipationKeys) t.summary[k] = std::abs(a.at(k).get<double>() - b.at(k).get<double>());
  const Table ta = read_table(ref + "/sph/history.csv"), tb = read_table(pert + "/sph/history.csv");
  for (const auto& c : kDissipationColumns) {
    const std::size_t i = ta.column(c);
    double m = 0.0;
    for (std::size_t r = 0; r < std::min(ta.rows.size(), tb.rows.size()); ++r)
      m = std::max(m, std::abs(ta.rows[r][i] - tb.rows[r][i]));
    t.column[c] = m;
  }
  return t;
}

/// Largest relative differences against the serial run: of the quantities compared for equality,
/// and of the dissipation figures (the identity table of the note).
struct Differences {
  double exact = 0.0, dissipation = 0.0;
};

/// Compares a run with the serial reference, recording failures.
Differences compare_runs(const std::string& ref, const std::string& run, const Tolerances& tol, int ranks)
{
  Differences out;
  double& max_rel = out.exact;
  auto rel = [](double a, double b) { return a == b ? 0.0 : std::abs(a - b) / std::max(std::abs(a), std::abs(b)); };
  const auto a = read_summary(ref, "sph"), b = read_summary(run, "sph");
  EXPECT_EQ(b.at("status"), "completed") << run;
  EXPECT_EQ(b.at("ranks").get<int>(), ranks) << run;
  for (const auto& [k, va] : a.items()) {
    if (kTimingKeys.count(k)) continue;
    if (!b.contains(k)) {
      ADD_FAILURE() << run << ": summary lacks " << k;
      continue;
    }
    const auto& vb = b.at(k);
    if (va.is_number_float() && kDissipationKeys.count(k)) {
      const double d = std::abs(va.get<double>() - vb.get<double>());
      out.dissipation = std::max(out.dissipation, rel(va.get<double>(), vb.get<double>()));
      EXPECT_LE(d, tol.summary.at(k)) << run << ": " << k << " " << va << " vs " << vb
                                      << " (1-ulp perturbation moves it by " << tol.summary.at(k) << ")";
    } else {
      if (va.is_number() && vb.is_number()) max_rel = std::max(max_rel, rel(va.get<double>(), vb.get<double>()));
      EXPECT_EQ(va, vb) << run << ": summary key " << k << " differs from the serial run";
    }
  }
  const Table ta = read_table(ref + "/sph/history.csv"), tb = read_table(run + "/sph/history.csv");
  EXPECT_EQ(ta.columns, tb.columns);
  EXPECT_EQ(ta.rows.size(), tb.rows.size()) << run;
  for (std::size_t r = 0; r < std::min(ta.rows.size(), tb.rows.size()); ++r)
    for (std::size_t c = 0; c < ta.columns.size(); ++c) {
      const double x = ta.rows[r][c], y = tb.rows[r][c];
      if (tol.column.count(ta.columns[c])) {
        out.dissipation = std::max(out.dissipation, rel(x, y));
        EXPECT_LE(std::abs(x - y), tol.column.at(ta.columns[c])) << run << ": " << ta.columns[c] << " row " << r;
      } else {
        max_rel = std::max(max_rel, rel(x, y));
        EXPECT_EQ(x, y) << run << ": history " << ta.columns[c] << " row " << r << " differs from the serial run";
      }
    }
  // VTU frames (x, v, F, Cauchy stress, eps_p per node) and the .pvd: on one rank byte for byte the
  // serial files; on more, each frame's pieces (.pvtu, io/vtu_series.h) merged by the compare reader
  // are the serial frame bit for bit (series_equal.h).
  if (ranks == 1) {
    for (const auto& e : std::filesystem::directory_iterator(ref + "/sph/frames")) {
      const std::string other = run + "/sph/frames/" + e.path().filename().string();
      EXPECT_TRUE(read_text(e.path().string()) == read_text(other)) << other << " differs from the serial frame";
    }
  } else {
    EXPECT_EQ(series_difference(ref, run, "sph"), "") << run;
  }
  EXPECT_TRUE(read_text(ref + "/case.resolved.toml") == read_text(run + "/case.resolved.toml"));
  return out;
}

void identity_on_ranks(const std::string& label, const std::string& case_file, std::vector<std::string> sets,
                       const std::string& perturbation)
{
  const std::string ref = dir_of(label + "_serial");
  std::filesystem::remove_all(ref);
  ASSERT_EQ(run_sphfem(0, run_args(case_file, sets, ref), ref + ".log"), 0) << read_text(ref + ".log");
  Tolerances tol;
  if (!perturbation.empty()) {
    const std::string pert = dir_of(label + "_ulp");
    std::filesystem::remove_all(pert);
    auto psets = sets;
    psets.push_back(perturbation);
    ASSERT_EQ(run_sphfem(0, run_args(case_file, psets, pert), pert + ".log"), 0) << read_text(pert + ".log");
    tol = perturbation_tolerances(ref, pert);
    for (const auto& [k, v] : tol.summary) std::printf("%s: 1-ulp perturbation moves %s by %.3e\n", label.c_str(), k.c_str(), v);
    // A 1-ulp perturbation need not reach the dissipation's last bits within a short run (at the
    // state-based step the first 10 us are 78 steps, and it moved it by 0), so each tolerance is at
    // least the summation bound of the one sum whose order the partition changes: the dissipation,
    // a sum over particles each step accumulated over the steps, of terms of one sign. Any two orders
    // of such a sum differ by at most 2 (n_particles + n_steps) u D (Higham, Accuracy and Stability,
    // 2nd ed., section 4.2, recursive summation, twice), u = 2^-53; the relative figures divide it by
    // their scale, the initial energy K(0) (no strain or gravity energy at t = 0); the history
    // columns add one unit of their 13th printed digit ({:.12e}).
    const auto s = read_summary(ref, "sph");
    const double u = std::ldexp(1.0, -53), D = s.at("plastic_dissipation_J").get<double>();
    const double bound = 2.0 * (s.at("n_nodes").get<double>() + s.at("n_steps").get<double>()) * u * D;
    const double e0 = s.at("initial_energy_J").get<double>();
    for (auto& [k, v] : tol.summary)
      v = std::max(v, (k == "energy_error_rel" || k == "energy_balance_error_rel") ? bound / e0 : bound);
    const Table t = read_table(ref + "/sph/history.csv");
    for (auto& [c, v] : tol.column) {
      double vmax = 0.0;
      for (const auto& row : t.rows) vmax = std::max(vmax, std::abs(row[t.column(c)]));
      v = std::max(v, bound + 1e-12 * vmax);
    }
    // The bound must be a real, non-zero figure, or the comparison would be a vacuous equality.
    EXPECT_GT(tol.summary.at("plastic_dissipation_J"), 0.0);
  } else {
    for (const auto& k : kDissipationKeys) tol.summary[k] = 0.0;  // elastic: no dissipation, all exact
    for (const auto& c : kDissipationColumns) tol.column[c] = 0.0;
  }
  for (int ranks = 1; ranks <= 4; ++ranks) {
    const std::string out = dir_of(fmt::format("{}_np{}", label, ranks));
    std::filesystem::remove_all(out);
    ASSERT_EQ(run_sphfem(ranks, run_args(case_file, sets, out), out + ".log"), 0) << read_text(out + ".log");
    const Differences d = compare_runs(ref, out, tol, ranks);
    std::printf("%s: %d rank%s: max relative difference against the serial run: %.3e (history, metrics, "
                "frames), %.3e (dissipation figures)\n",
                label.c_str(), ranks, ranks == 1 ? "" : "s", d.exact, d.dissipation);
  }
}

}  // namespace

TEST(MpiSph, CylinderOnOneToFourRanksIsBitwiseTheSerialRun)
{
  identity_on_ranks("cylinder", std::string(SPHFEM_SOURCE_DIR) + "/cases/oscillating_cylinder/case.toml",
                    {"discretisation.spacing=0.16"}, "");
}

TEST(MpiSph, TaylorBarR2p5First10usOnOneToFourRanksIsBitwiseTheSerialRun)
{
  identity_on_ranks("taylor", std::string(SPHFEM_SOURCE_DIR) + "/cases/taylor_bar/case.toml",
                    {"discretisation.spacing=0.00128", "time.end=10e-6"},
                    "initial.velocity=[0.0,-227.00000000000003,0.0]");
}
