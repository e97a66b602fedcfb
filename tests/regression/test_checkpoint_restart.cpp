// Checkpoint, restart and clean interruption (issue 15 items 4, 5), through the sphfem executable.
// Bitwise: a run cut at step N/2 (--max-steps, checkpoints on) and continued with
// `sphfem run --restart DIR` writes the same bytes as the uninterrupted run (history.csv, every VTU
// frame, the .pvd, case.resolved.toml, summary.json apart from its timings), at 1 and 2 threads.
// Cases: the Taylor bar (J2 history, rigid wall, the state-based step) at R/2.5 cut to 5 us with frames
// every 1 us, and the 2-D dam break (fluid: list rebuilds, Morton reordering) to 0.02 s; the FE
// solver in fem_checkpoint_restart_test.cpp. The overrides (end time, frame interval)
// make the runs short and put frames inside them; each test's name says so.
// Refusals exit 2 naming the reason; SIGINT / SIGTERM stop with status "interrupted", a checkpoint
// and 130 / 143, and the restart after a signal again equals the uninterrupted run; a second
// signal and kill -9 leave only whole files.
#include "common/restart_test.h"

#include "compare/series.h"
#include "io/checkpoint.h"
#include "io/run_checkpoint.h"

using namespace restart_test;

namespace {

const std::string kTaylor = std::string(SPHFEM_SOURCE_DIR) + "/cases/taylor_bar/case.toml";
const std::string kCylinder = std::string(SPHFEM_SOURCE_DIR) + "/cases/oscillating_cylinder/case.toml";
const std::string kDamBreak = std::string(SPHFEM_SOURCE_DIR) + "/cases/dam_break_2d/case.toml";

/// The Taylor bar at R/2.5 to `end` (5 us: 28 steps; 80 us: about 2600), frames every 1 us.
std::vector<std::string> short_taylor(const std::string& solver, bool adaptive, const char* end = "5e-6")
{
  std::vector<std::string> a = {"run",   kTaylor, "--solver", solver, "--set", "discretisation.spacing=0.00128",
                                "--set", std::string("time.end=") + end, "--set", "output.vtu_interval=1e-6"};
  (void)adaptive;  // every solid step is the stable step of the current state (docs/method.md, "Time step")
  return a;
}

std::string dir(const std::string& name) { return fs::absolute("checkpoint_runs/" + name).string(); }

/// A finished cut run with a checkpoint, for the refusal tests: one per test (ctest runs each test
/// in its own process, two at a time, so a shared directory was removed under a running test).
std::string checkpointed_run()
{
  static const std::string d = [] {
    const std::string out = dir(std::string("refusal_base_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(out);
    fs::create_directories(out);
    auto args = short_taylor("sph", false);
    args.insert(args.end(), {"--out", out, "--quiet", "--max-steps", "10", "--checkpoint-interval", "1e9"});
    EXPECT_EQ(run(args, out + ".log"), 0) << read_bytes(out + ".log");
    return out;
  }();
  return d;
}

/// A copy of the checkpointed run to tamper with.
std::string tamper_copy(const std::string& name)
{
  const std::string d = dir(name);
  fs::remove_all(d);
  fs::copy(checkpointed_run(), d, fs::copy_options::recursive);
  return d;
}

void expect_refused(const std::vector<std::string>& args, const std::string& reason_regex, const std::string& log)
{
  fs::remove(log);
  EXPECT_EQ(run(args, log), 2) << read_bytes(log);
  EXPECT_TRUE(std::regex_search(read_bytes(log), std::regex(reason_regex))) << read_bytes(log);
}

}  // namespace

TEST(CheckpointRestart, SphSolidTaylorBarShortAdaptiveIsBitwise)
{
  // Cut at step 17 of 28: inside an output interval (about 6 steps per microsecond there).
  expect_restart_bitwise(dir("sph_taylor"), short_taylor("sph", true), 17);
}

TEST(CheckpointRestart, FluidDamBreak2dShortIsBitwise)
{
  expect_restart_bitwise(dir("fluid_dam_break"),
                         {"run", kDamBreak, "--set", "time.end=0.02", "--set", "output.vtu_interval=0.01"}, 157);
}

TEST(CheckpointRestart, RefusesAnotherCase)
{
  // The case file given with --restart (read with the checkpoint's overrides) must resolve to the
  // checkpoint's case: the Taylor bar with another yield stress, and another case, are refused.
  const std::string d = tamper_copy("other_case");
  const std::string other = dir("other_case.toml");
  std::string text = read_bytes(kTaylor);
  const std::size_t at = text.find("yield_stress = 0.4e9");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 20, "yield_stress = 0.5e9");
  std::ofstream(other) << text;
  expect_refused({"run", other, "--restart", d, "--quiet"}, "of another case: .*yield_stress", d + ".log");
  expect_refused({"run", kCylinder, "--restart", d, "--quiet"}, "of another case", d + ".log");
  // The same case file continues.
  EXPECT_EQ(run({"run", kTaylor, "--restart", d, "--quiet"}, d + ".log"), 0) << read_bytes(d + ".log");
}

TEST(CheckpointRestart, RefusesACorruptedTruncatedOrForeignCheckpoint)
{
  {
    const std::string d = tamper_copy("corrupted");
    const std::string path = d + "/sph/checkpoint/state.bin";
    std::string bytes = read_bytes(path);
    bytes[bytes.size() / 2] ^= 0x20;
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    expect_refused({"run", "--restart", d, "--quiet"}, "state\\.bin: corrupted", d + ".log");
  }
  {
    const std::string d = tamper_copy("truncated");
    const std::string path = d + "/sph/checkpoint/state.bin";
    fs::resize_file(path, fs::file_size(path) - 1000);
    expect_refused({"run", "--restart", d, "--quiet"}, "state\\.bin: truncated", d + ".log");
  }
  {
    // Another build: the meta section's build id changed, the header's hash made to match again
    // (the format of docs/outputs.md: hash = FNV-1a 64 of the bytes after the 32-byte header, at 24).
    const std::string d = tamper_copy("foreign_build");
    const std::string path = d + "/sph/checkpoint/state.bin";
    std::string bytes = read_bytes(path);
    const std::size_t at = bytes.find("\"build\": \"");
    ASSERT_NE(at, std::string::npos);
    char& c = bytes[at + 10];
    c = c == 'x' ? 'y' : 'x';
    const std::uint64_t h = sphfem::io::fnv1a64(bytes.data() + 32, bytes.size() - 32);
    std::memcpy(bytes.data() + 24, &h, sizeof h);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    expect_refused({"run", "--restart", d, "--quiet"}, "written by another build", d + ".log");
  }
  {
    const std::string d = tamper_copy("missing");
    fs::remove(d + "/sph/checkpoint/state.bin");
    expect_refused({"run", "--restart", d, "--quiet"}, "state\\.bin: cannot be read", d + ".log");
  }
}

TEST(CheckpointRestart, CheckpointIntervalKeepsOneCompleteFile)
{
  // output.checkpoint_interval (the case key) every 2 us over 5 us: one state.bin, of the last
  // checkpoint (t = 4 us), and no temporary file left.
  const std::string d = dir("interval");
  fs::remove_all(d);
  auto args = short_taylor("sph", false);
  args.insert(args.end(), {"--set", "output.checkpoint_interval=2e-6", "--out", d, "--quiet"});
  ASSERT_EQ(run(args, d + ".log"), 0) << read_bytes(d + ".log");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(d + "/sph/checkpoint")) files.push_back(e.path().filename().string());
  EXPECT_EQ(files, std::vector<std::string>{"state.bin"});
  const sphfem::io::CheckpointReader ck(d + "/sph/checkpoint/state.bin");
  const auto meta = sphfem::io::read_checkpoint_meta(ck);
  const auto summary = nlohmann::json::parse(read_bytes(d + "/summary.json"))["sph"];
  EXPECT_NEAR(meta["time_s"].get<double>(), 4e-6, 1e-9);  // the last step ending at or after 4 us
  EXPECT_LT(meta["step"].get<long>(), summary["n_steps"].get<long>());
}

namespace {

/// Starts the short Taylor bar, waits for `rows` history rows, sends `signals` (in a burst), and
/// returns the exit code.
int interrupt_run(const std::string& d, const std::vector<int>& signals, std::size_t rows,
                  const std::vector<std::string>& extra = {})
{
  fs::remove_all(d);
  auto args = short_taylor("sph", true, "80e-6");
  args.insert(args.end(), {"--out", d, "--threads", "1"});
  args.insert(args.end(), extra.begin(), extra.end());
  const pid_t pid = spawn(args, d + ".log");
  EXPECT_TRUE(wait_for_lines(d + "/sph/history.csv", rows, pid)) << "the run ended before the signal";
  for (int s : signals) {
    kill(pid, s);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // standard signals do not queue
  }
  return wait_exit(pid);
}

/// Every output of a run directory is whole: the history rows complete, summary.json valid JSON,
/// the .pvd and every frame it lists readable by VTK, the checkpoint (if any) valid.
void expect_whole_files(const std::string& d)
{
  const std::string hist = d + "/sph/history.csv";
  std::ifstream is(hist);
  std::string header;
  ASSERT_TRUE(std::getline(is, header));
  const auto columns = std::count(header.begin(), header.end(), ',');
  std::size_t rows = 0;
  for (std::string line; std::getline(is, line); ++rows) EXPECT_EQ(std::count(line.begin(), line.end(), ','), columns);
  EXPECT_GE(rows, 1u);
  if (fs::exists(d + "/summary.json")) {
    EXPECT_NO_THROW(nlohmann::json::parse(read_bytes(d + "/summary.json")));
  }
  const auto series = sphfem::compare::read_pvd(d + "/sph/frames/sph.pvd");
  EXPECT_GE(series.files.size(), 1u);
  for (std::size_t i = 0; i < series.files.size(); ++i) EXPECT_NO_THROW(series.read(i)) << series.files[i];
  if (fs::exists(d + "/sph/checkpoint/state.bin")) {
    EXPECT_NO_THROW(sphfem::io::CheckpointReader(d + "/sph/checkpoint/state.bin"));
  }
}

}  // namespace

/// The uninterrupted 80 us Taylor bar the interrupted runs are compared with (long enough, about
/// 2600 steps, that a signal sent after the first rows arrives mid-run). One directory per test:
/// ctest runs each test in its own process, two at a time, and a shared directory was rewritten by
/// one while the other compared with it.
static std::string whole_taylor_80us()
{
  static const std::string d = [] {
    const std::string out =
        dir(std::string("whole_80us_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(out);
    auto a = short_taylor("sph", true, "80e-6");
    a.insert(a.end(), {"--out", out, "--threads", "1", "--quiet"});
    EXPECT_EQ(run(a, out + ".log"), 0) << read_bytes(out + ".log");
    return out;
  }();
  return d;
}

TEST(Interruption, SigintStopsWithACheckpointAndTheRestartIsBitwise)
{
  const std::string d = dir("sigint");
  EXPECT_EQ(interrupt_run(d, {SIGINT}, 4), 130) << read_bytes(d + ".log");
  const auto summary = nlohmann::json::parse(read_bytes(d + "/summary.json"));
  EXPECT_EQ(summary["sph"]["status"], "interrupted");
  EXPECT_TRUE(fs::exists(d + "/sph/checkpoint/state.bin"));
  EXPECT_NE(read_bytes(d + ".log").find("continue with: sphfem run --restart"), std::string::npos);
  ASSERT_EQ(run({"run", "--restart", d, "--threads", "1", "--quiet"}, d + ".log"), 0) << read_bytes(d + ".log");
  expect_same_outputs(whole_taylor_80us(), d);
}

TEST(Interruption, SigtermStopsWith143)
{
  const std::string d = dir("sigterm");
  EXPECT_EQ(interrupt_run(d, {SIGTERM}, 3), 143) << read_bytes(d + ".log");
  EXPECT_EQ(nlohmann::json::parse(read_bytes(d + "/summary.json"))["sph"]["status"], "interrupted");
  expect_whole_files(d);
}

TEST(Interruption, SecondSignalLeavesOnlyWholeFiles)
{
  // Two signals: the second exits at once (128 + SIGINT) unless the first's clean stop was done.
  const std::string d = dir("double_sigint");
  EXPECT_EQ(interrupt_run(d, {SIGINT, SIGINT}, 3), 130) << read_bytes(d + ".log");
  expect_whole_files(d);
}

TEST(Interruption, Kill9LeavesOnlyWholeFilesAndTheRestartFromTheLastCheckpointIsBitwise)
{
  // kill -9 mid-run (checkpoints every 1 us): no handler runs; the atomic writes leave whole files
  // (a *.tmp<pid> sibling may remain; the restart removes it), and the run continues from its last
  // checkpoint to the uninterrupted result.
  const std::string d = dir("kill9");
  EXPECT_EQ(interrupt_run(d, {SIGKILL}, 4, {"--checkpoint-interval", "1e-6"}), 128 + SIGKILL);
  expect_whole_files(d);
  ASSERT_TRUE(fs::exists(d + "/sph/checkpoint/state.bin"));
  ASSERT_EQ(run({"run", "--restart", d, "--threads", "1", "--quiet"}, d + ".log"), 0) << read_bytes(d + ".log");
  expect_same_outputs(whole_taylor_80us(), d);
}
