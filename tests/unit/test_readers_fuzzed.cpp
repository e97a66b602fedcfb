// Inputs found by the libFuzzer harnesses of tests/fuzz (tests/fuzz/README.md), each checked here
// against the reader's contract so that the normal build keeps them fixed: a bad file is rejected
// with the reader's own error (CompareError / CaseError, CLI exit code 2) naming the file, never
// another exception (exit 1) or a crash. The same inputs are in tests/fuzz/corpus/<harness>/.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "compare/series.h"

using namespace sphfem::compare;
namespace fs = std::filesystem;

namespace {

/// Writes `text` to a scratch file of this test and returns its path.
std::string write_scratch(const std::string& name, const std::string& text)
{
  const fs::path dir = fs::temp_directory_path() / "sphfem_test_readers_fuzzed";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

/// The reader's message for `path`, or "" when it did not throw CompareError. Another exception
/// type propagates and fails the test (the bug the fuzzer found).
template <class Read>
std::string compare_error(Read read, const std::string& path)
{
  try {
    read(path);
  } catch (const CompareError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// fuzz_pvd_series, corpus/fuzz_pvd_series/crash_empty_timestep.pvd and crash_nan_timestep.pvd:
// the timestep went through std::stod, which threw std::invalid_argument for "" (so `sphfem compare`
// exited 1 with "stod") and accepted "nan", "1.5s" (as 1.5) and threw std::out_of_range for 1e999.
TEST(PvdSeriesFuzzed, TimestepThatIsNotAFiniteNumberIsACompareErrorNamingFileAndValue)
{
  for (const std::string bad : {"", "nan", "inf", "1.5s", " 1", "1e999", "0x", "-"}) {
    const std::string path = write_scratch("bad_time.pvd", "<DataSet timestep=\"" + bad + "\" file=\"a.vtu\"/>");
    const std::string msg = compare_error(read_pvd, path);
    EXPECT_NE(msg.find(path), std::string::npos) << "timestep '" << bad << "': " << msg;
    EXPECT_NE(msg.find("timestep \"" + bad + "\" is not a finite number"), std::string::npos) << msg;
  }
}

// fuzz_pvd_series: a DataSet tag 300 000 characters long overflowed the stack (ASan stack-overflow
// in libstdc++'s recursive std::regex executor, which recursed once per character of [^>]*). The
// scanner that replaced the regex reads it; the attributes around the long one still count.
TEST(PvdSeriesFuzzed, VeryLongTagIsReadWithoutOverflowingTheStack)
{
  const std::string path = write_scratch(
      "long_tag.pvd", "<DataSet timestep=\"0.25\" file=\"a.vtu\" group=\"" + std::string(300000, 'g') + "\"/>");
  const Series s = read_pvd(path);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s.times[0], 0.25);
  EXPECT_EQ(fs::path(s.files[0]).filename(), "a.vtu");
}

// The hand-written scanner keeps the regular expressions' rules: attributes in any order, blanks
// around '=', a name only as a whole word (xfile= is not file=), <DataSetX> another element, and
// a DataSet lacking either attribute an error.
TEST(PvdSeriesFuzzed, ScannerKeepsTheAttributeRulesOfTheFormerRegularExpressions)
{
  const std::string path = write_scratch(
      "order.pvd", "<Collection>\n<DataSetX timestep=\"9\" file=\"x.vtu\"/>\n"
                   "<DataSet xfile=\"no.vtu\" file = \"b.vtu\" part=\"0\" timestep =\"1e-3\"/>\n"
                   "<DataSet\ttimestep=\"2.0e-03\"\nfile=\"/abs/c.vtu\"/>\n</Collection>");
  const Series s = read_pvd(path);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.times[0], 1e-3);
  EXPECT_EQ(s.times[1], 2e-3);
  EXPECT_EQ(fs::path(s.files[0]).filename(), "b.vtu");
  EXPECT_EQ(s.files[1], "/abs/c.vtu");
  const std::string missing = write_scratch("no_file.pvd", "<DataSet timestep=\"0\" xfile=\"a.vtu\"/>");
  EXPECT_NE(compare_error(read_pvd, missing).find("without timestep or file"), std::string::npos);
}
