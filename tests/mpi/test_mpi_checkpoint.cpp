// Checkpoints, restarts and clean interruption under mpirun (issue 14 item 3, issue 15 items 4-5),
// and the errors that remain refusals under MPI (printed once).
//
// A checkpoint under MPI is the serial file written by rank 0 from the state gathered there
// (sph/total_lagrangian_checkpoint.cpp, fem_reference/explicit_solid_checkpoint.h); the per-rank
// accumulators (plastic dissipation, FE strain energy and wall projections) are kept rank by rank.
// Expectations, from outside the code under test:
//   - same rank count: the restarted run equals the uninterrupted run on that rank count byte for
//     byte (history, frames, case, every summary key but the timings): the state each rank steps
//     on is what it held, and each rank's share of the sums continues;
//   - another rank count (allowed: the state is global): every figure that is not a cross-rank sum
//     equals the uninterrupted run's; the cross-rank sums (dissipation, strain energy and the
//     totals and energy errors built from them) differ by at most the summation bound of
//     tests/mpi/test_sph_identity.cpp, 2 (n_nodes + n_steps) u |S| (Higham, Accuracy and Stability,
//     2nd ed., section 4.2, recursive summation of same-sign terms, twice; u = 2^-53), plus one unit
//     of the 13th printed digit of history.csv ({:.12e}).
// Sizes: the Taylor bar at R/2.5 (its convergence study's coarsest level) cut short, as the MPI
// identity tests do; the cylinder at its CI spacing 0.16 m.
#include <cmath>
#include <csignal>
#include <filesystem>
#include <set>

#include <gtest/gtest.h>

#include "tests/common/restart_test.h"
#include "io/run_checkpoint.h"
#include "mpi_run.h"
#include "series_equal.h"

using namespace sphfem::mpitest;
namespace fs = std::filesystem;

namespace {

const std::string kTaylor = std::string(SPHFEM_SOURCE_DIR) + "/cases/taylor_bar/case.toml";
const std::string kCylinder = std::string(SPHFEM_SOURCE_DIR) + "/cases/oscillating_cylinder/case.toml";
const std::string kMmsBox = std::string(SPHFEM_SOURCE_DIR) + "/cases/mms_box/case.toml";
const std::string kDamBreak = std::string(SPHFEM_SOURCE_DIR) + "/cases/dam_break_2d/case.toml";

std::string dir_of(const std::string& name) { return (fs::current_path() / name).string(); }

/// mpi_run.h's environment, and ranks that yield while they wait (several ranks per core on a
/// 2-core CI machine: busy polling stalls every collective for a time slice, fem_mpi_run.cmake).
struct YieldingRanks : ::testing::Environment {
  void SetUp() override
  {
    set_mpi_environment();
    setenv("OMPI_MCA_mpi_yield_when_idle", "1", 1);
  }
};
const auto* const kYield = ::testing::AddGlobalTestEnvironment(new YieldingRanks);

/// `sphfem run CASE --solver S --quiet` with the Taylor bar's short R/2.5 overrides and `extra`: the
/// subject is the MPI checkpoint / signal machinery, not the case's physics, so the coarsest level of
/// its convergence study (1.28 mm) through impact and the plastic front (10-30 us) keeps four runs per
/// test in seconds; the test names say "CoarsestShort".
std::string taylor_args(const std::string& solver, const std::string& end, const std::string& out,
                        const std::string& extra = "")
{
  return fmt::format("run {} --solver {} --quiet --out {} --set discretisation.spacing=0.00128 --set time.end={} "
                     "--set output.vtu_interval=2e-6 {}",
                     kTaylor, solver, out, end, extra);
}

/// The summary keys and history columns that are floating-point sums across ranks (the rest is
/// computed on rank 0 from the gathered state, or reduced by max or as integers, exact in any order).
const std::set<std::string> kRankSummedKeys = {"plastic_dissipation_J", "final_energy_J", "energy_error_rel",
                                               "energy_balance_error_rel"};
const std::set<std::string> kRankSummedColumns = {"plastic_dissipation_J", "strain_J", "total_J"};

/// How run b may depart from run a.
struct Expect {
  bool same_partition = true;  ///< the same rank count: partition figures and frames compared too
  bool sums_exact = true;      ///< the rank-summed figures bitwise (else within the summation bound)
};

/// Run `b` against the uninterrupted run `a` (solver `solver`): every output byte for byte and every
/// summary key but the timings equal, except as `e` allows. Frames are compared on the same
/// partition only (under MPI a frame's layout may follow the rank count: issue 14 item 3's per-rank
/// pieces); the positions, velocities and stresses they hold reach the history (tip, lengths,
/// radii, energies) and the summary, compared in every case.
void expect_continues(const std::string& a, const std::string& b, const std::string& solver, Expect e)
{
  const std::string tag = a + " vs " + b;
  const auto sa = read_summary(a, solver), sb = read_summary(b, solver);
  // The summation bound (banner), relative to the sum: n_nodes + n_steps additions, + 4 for the
  // sum over at most 4 ranks.
  const double u = std::ldexp(1.0, -53);
  const double bound = 2.0 * (sa.at("n_nodes").get<double>() + sa.at("n_steps").get<double>() + 4.0) * u;
  const double e0 = std::abs(sa.at("initial_energy_J").get<double>());
  const double total = std::abs(sa.at("final_energy_J").get<double>());  // >= each rank-summed part
  EXPECT_EQ(sb.at("status"), "completed") << b;
  std::size_t compared = 0;
  for (const auto& [k, va] : sa.items()) {
    if (restart_test::is_timing_key(k) || k == "build") continue;
    if (!e.same_partition && (k == "mpi" || k == "ranks")) continue;
    ASSERT_TRUE(sb.contains(k)) << tag << ": " << k;
    const auto& vb = sb.at(k);
    ++compared;
    if (k == "mpi") {  // partition and halo figures, the per-rank timings apart
      for (const auto& [m, x] : va.items())
        if (m != "step_s_max_rank" && m != "peak_rss_bytes_max_rank") {
          EXPECT_EQ(x, vb.at(m)) << tag << ": mpi." << m;
        }
      continue;
    }
    if (!e.sums_exact && kRankSummedKeys.count(k)) {
      const double x = va.get<double>(), y = vb.get<double>();
      const double tol = bound * (k == "energy_error_rel" || k == "energy_balance_error_rel" ? total / e0 : total);
      EXPECT_LE(std::abs(x - y), tol) << tag << ": " << k << " " << x << " vs " << y << " (bound " << tol << ")";
      continue;
    }
    EXPECT_EQ(va, vb) << tag << ": summary key " << k;
  }
  EXPECT_GT(compared, 30u) << tag;
  const std::string ha = a + "/" + solver + "/history.csv", hb = b + "/" + solver + "/history.csv";
  if (e.sums_exact) {
    EXPECT_TRUE(read_text(ha) == read_text(hb)) << tag << ": history.csv differs";
  }
  const Table ta = read_table(ha), tb = read_table(hb);
  ASSERT_EQ(ta.columns, tb.columns) << tag;
  ASSERT_EQ(ta.rows.size(), tb.rows.size()) << tag;
  for (std::size_t c = 0; c < ta.columns.size(); ++c) {
    const bool summed = !e.sums_exact && kRankSummedColumns.count(ta.columns[c]);
    double vmax = 0.0;
    for (const auto& row : ta.rows) vmax = std::max(vmax, std::abs(row[c]));
    for (std::size_t r = 0; r < ta.rows.size(); ++r) {
      if (summed)  // + one unit of the 13th printed digit
        EXPECT_LE(std::abs(ta.rows[r][c] - tb.rows[r][c]), bound * vmax + 1e-12 * vmax)
            << tag << ": " << ta.columns[c] << " row " << r;
      else
        EXPECT_EQ(ta.rows[r][c], tb.rows[r][c]) << tag << ": " << ta.columns[c] << " row " << r;
    }
  }
  EXPECT_TRUE(read_text(a + "/case.resolved.toml") == read_text(b + "/case.resolved.toml")) << tag;
  if (!e.same_partition) return;
  std::size_t frames = 0;
  for (const auto& f : fs::directory_iterator(a + "/" + solver + "/frames")) {
    const std::string other = b + "/" + solver + "/frames/" + f.path().filename().string();
    EXPECT_TRUE(read_text(f.path().string()) == read_text(other)) << other << " differs from " << f.path();
    ++frames;
  }
  EXPECT_GE(frames, 3u) << tag;
  for (const auto& f : fs::directory_iterator(b + "/" + solver + "/frames"))
    EXPECT_TRUE(fs::exists(a + "/" + solver + "/frames/" + f.path().filename().string())) << f.path();
}

/// The 10 us Taylor bar on 2 ranks whole, then cut at step 37 (inside an output interval) with
/// checkpoints on, restarted on 2, 1 and 3 ranks (a copy of the cut run each).
void checkpoint_restart_on_ranks(const std::string& solver)
{
  const std::string base = dir_of("mpi_ckpt_" + solver);
  fs::remove_all(base);
  fs::create_directories(base);
  const std::string whole = base + "/whole", cut = base + "/cut", log = base + "/runs.log";
  ASSERT_EQ(run_sphfem(2, taylor_args(solver, "10e-6", whole), log), 0) << read_text(log);
  ASSERT_EQ(run_sphfem(2, taylor_args(solver, "10e-6", cut, "--max-steps 37 --checkpoint-interval 1e9"), log), 0)
      << read_text(log);
  const auto meta =
      sphfem::io::read_checkpoint_meta(sphfem::io::CheckpointReader(cut + "/" + solver + "/checkpoint/state.bin"));
  EXPECT_EQ(meta.at("ranks").get<int>(), 2);  // the rank count that wrote it
  EXPECT_EQ(meta.at("step").get<long>(), 37);
  for (const int ranks : {2, 1, 3}) {
    const std::string d = fmt::format("{}/restart_np{}", base, ranks);
    fs::copy(cut, d, fs::copy_options::recursive);
    ASSERT_EQ(run_sphfem(ranks == 1 ? 0 : ranks, fmt::format("run --restart {} --solver {} --quiet", d, solver), log),
              0)
        << read_text(log);
    expect_continues(whole, d, solver, ranks == 2 ? Expect{} : Expect{false, false});
  }
}

/// The pids of the processes whose parent is `parent` (mpirun's ranks).
std::vector<pid_t> children_of(pid_t parent)
{
  std::vector<pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string stat = read_text(e.path().string() + "/stat");
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    std::string state;
    long ppid = 0;
    rest >> state >> ppid;
    if (ppid == parent && stat.find("(sphfem)") != std::string::npos) out.push_back(std::stoi(name));
  }
  return out;
}

/// Starts `args` under `mpirun -np 2`, waits for `rows` history rows, sends `sig` to ONE rank (the
/// other learns of it through the step's max-reduction), returns mpirun's exit code.
int interrupt_one_rank(const std::string& args, const std::string& history, std::size_t rows, int sig,
                       const std::string& log)
{
  set_mpi_environment();
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd = fmt::format("exec {} -np 2 --oversubscribe --bind-to none {} {} > {} 2>&1", SPHFEM_MPIEXEC,
                                        SPHFEM_BINARY, args, log);
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  EXPECT_TRUE(restart_test::wait_for_lines(history, rows, pid)) << "the run ended before the signal";
  std::vector<pid_t> ranks;
  for (int i = 0; i < 200 && ranks.size() < 2; ++i) {
    ranks = children_of(pid);
    if (ranks.size() < 2) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(ranks.size(), 2u) << "the ranks of mpirun " << pid;
  if (!ranks.empty()) kill(ranks.back(), sig);
  return restart_test::wait_exit(pid);
}

/// The 30 us Taylor bar on 2 ranks whole; the same run signalled on one rank after 4 history rows:
/// exit 128 + signal, status "interrupted", a checkpoint; its restart on 2 ranks equals the whole run.
void interrupt_and_restart(const std::string& solver, int sig)
{
  const std::string base = dir_of(fmt::format("mpi_signal_{}_{}", solver, sig));
  fs::remove_all(base);
  fs::create_directories(base);
  const std::string whole = base + "/whole", stopped = base + "/stopped", log = base + "/runs.log";
  ASSERT_EQ(run_sphfem(2, taylor_args(solver, "30e-6", whole), log), 0) << read_text(log);
  EXPECT_EQ(interrupt_one_rank(taylor_args(solver, "30e-6", stopped), stopped + "/" + solver + "/history.csv", 4, sig,
                               base + "/stopped.log"),
            128 + sig)
      << read_text(base + "/stopped.log");
  const std::string slog = read_text(base + "/stopped.log");
  EXPECT_EQ(read_summary(stopped, solver).at("status"), "interrupted");
  EXPECT_TRUE(fs::exists(stopped + "/" + solver + "/checkpoint/state.bin"));
  EXPECT_NE(slog.find("continue with: mpirun -np 2 sphfem run --restart"), std::string::npos) << slog;
  ASSERT_EQ(run_sphfem(2, fmt::format("run --restart {} --solver {} --quiet", stopped, solver), log), 0)
      << read_text(log);
  expect_continues(whole, stopped, solver, Expect{});
}

std::size_t count_of(const std::string& text, const std::string& what)
{
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(MpiCheckpoint, SphTaylorBarCoarsestShortCheckpointOn2RanksRestartsBitwiseOn2AndWithinTheSumBoundOn1And3)
{
  checkpoint_restart_on_ranks("sph");
}

TEST(MpiCheckpoint, FemTaylorBarCoarsestShortCheckpointOn2RanksRestartsBitwiseOn2AndWithinTheSumBoundOn1And3)
{
  checkpoint_restart_on_ranks("fem");
}

TEST(MpiInterruption, FemTaylorBarCoarsestShortSigintToOneRankStopsBothWith130AndTheRestartIsBitwise)
{
  interrupt_and_restart("fem", SIGINT);
}

TEST(MpiInterruption, SphTaylorBarCoarsestShortSigtermToOneRankStopsBothWith143AndTheRestartIsBitwise)
{
  interrupt_and_restart("sph", SIGTERM);
}

// Hourglass control under MPI (issue 14 item 2): the hourglass force of row a reads x_b and F_b,
// received from the halo's owners each step, so the cylinder at its CI spacing with the override
// sph.hourglass_coefficient = 1 (the mms_cylinder study's value) is bitwise the serial run on 1 to
// 4 ranks (elastic: no rank-summed figure; -np 1 runs no halo, the identity tests cover it). The override must change the run (else the check is
// vacuous): its tip history differs from the shipped case's.
TEST(MpiSph, CylinderWithHourglassCoefficientOverrideOnTwoToFourRanksIsBitwiseTheSerialRun)
{
  const std::string args = "run " + kCylinder + " --solver sph --quiet --set discretisation.spacing=0.16 ";
  const std::string hg = "--set sph.hourglass_coefficient=1 ";
  const std::string serial = dir_of("mpi_hourglass_serial"), plain = dir_of("mpi_hourglass_off");
  fs::remove_all(serial);
  fs::remove_all(plain);
  ASSERT_EQ(run_sphfem(0, args + hg + "--out " + serial, serial + ".log"), 0) << read_text(serial + ".log");
  ASSERT_EQ(run_sphfem(0, args + "--out " + plain, plain + ".log"), 0) << read_text(plain + ".log");
  const Table on = read_table(serial + "/sph/history.csv"), off = read_table(plain + "/sph/history.csv");
  const std::size_t tip = on.column("tip_displacement_y_m");
  EXPECT_NE(on.rows.back()[tip], off.rows.back()[tip]) << "the hourglass override did not change the run";
  EXPECT_NE(read_text(serial + "/sph/history.csv"), read_text(plain + "/sph/history.csv"));
  for (int ranks = 2; ranks <= 4; ++ranks) {
    const std::string out = dir_of(fmt::format("mpi_hourglass_np{}", ranks));
    fs::remove_all(out);
    ASSERT_EQ(run_sphfem(ranks, args + hg + "--out " + out, out + ".log"), 0) << read_text(out + ".log");
    // Against the serial run: no partition figures (serial has none); every frame's pieces merged
    // by the compare reader bit for bit the serial frame (series_equal.h).
    expect_continues(serial, out, "sph", Expect{false, true});
    std::size_t frames = 0;
    EXPECT_EQ(series_difference(serial, out, "sph", &frames), "") << ranks << " ranks";
    EXPECT_GT(frames, 1u);
    const auto s = read_summary(out, "sph");
    if (ranks > 1) {
      EXPECT_GT(s.at("mpi").at("halo_particles_max").get<double>(), 0.0);
    }
  }
}

// What the distributed solvers still refuse (exit 2, before anything runs), each printed once (by
// rank 0) instead of once per rank: the manufactured source on either solver, fluid scenes.
TEST(MpiRefusals, ManufacturedAndFluidUnderMpiExit2WithTheReasonPrintedOnce)
{
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"run " + kMmsBox + " --solver sph --set discretisation.spacing=0.2",
       "[manufactured] under MPI (2 ranks): not supported yet"},
      {"run " + kMmsBox + " --solver fem --set discretisation.spacing=0.2", "[manufactured] runs on one MPI rank only"},
      {"run " + kDamBreak, "fluid scenes run on one rank only (2 ranks given)"}};
  int i = 0;
  for (const auto& c : cases) {
    const std::string out = dir_of(fmt::format("mpi_refusal_{}", i++));
    fs::remove_all(out);
    const int rc = run_sphfem(2, c.args + " --quiet --out " + out, out + ".log");
    const std::string log = read_text(out + ".log");
    EXPECT_EQ(rc, 2) << log;
    EXPECT_EQ(count_of(log, c.message), 1u) << log;
    EXPECT_EQ(count_of(log, "error: "), 1u) << log;
  }
}
