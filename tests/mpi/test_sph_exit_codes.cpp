// Failure paths of the TL-SPH solid under mpirun (issue 14 item 3): every rank takes the serial run's
// decision at the same step, so mpirun ends with the serial exit code and rank 0's summary says what
// the serial summary says.
#include <filesystem>

#include <gtest/gtest.h>

#include "mpi_run.h"

using namespace sphfem::mpitest;

namespace {
const std::string kCylinder = std::string(SPHFEM_SOURCE_DIR) + "/cases/oscillating_cylinder/case.toml";
std::string out_dir(const std::string& name) { return (std::filesystem::current_path() / name).string(); }
}  // namespace

// The runaway of tests/cli (time.step = 0.01 s, far above the stable step): the energy blow-up check
// of rank 0 stops both ranks at the serial run's step with its message (exit 3).
TEST(MpiSph, RunawayStopsEveryRankAtTheSerialStepWithExit3)
{
  const std::string args = "run " + kCylinder + " --set time.step=0.01 --set discretisation.spacing=0.16 --quiet --out ";
  const std::string serial = out_dir("mpi_runaway_serial"), mpi = out_dir("mpi_runaway_np2");
  std::filesystem::remove_all(serial);
  std::filesystem::remove_all(mpi);
  EXPECT_EQ(run_sphfem(0, args + serial, serial + ".log"), 3);
  EXPECT_EQ(run_sphfem(2, args + mpi, mpi + ".log"), 3) << read_text(mpi + ".log");
  const auto a = read_summary(serial, "sph"), b = read_summary(mpi, "sph");
  EXPECT_EQ(b.at("status"), "unstable");
  EXPECT_EQ(a.at("error"), b.at("error"));
  EXPECT_EQ(a.at("n_steps"), b.at("n_steps"));
}
