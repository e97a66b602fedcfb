// Checkpoint and restart of the FE reference (issue 15 item 4): the Taylor bar at R/2.5 cut to
// 5 us with frames every 1 us (the state-based step, J2 history at the Gauss points, the wall, the
// step controller), cut at step 31 of 62 (inside an output interval) with checkpoints on and restarted,
// equals the uninterrupted run byte for byte at 1 and 2 threads (tests/common/restart_test.h).
#include "common/restart_test.h"

TEST(CheckpointRestart, FemTaylorBarShortAdaptiveIsBitwise)
{
  const std::string tb = std::string(SPHFEM_SOURCE_DIR) + "/cases/taylor_bar/case.toml";
  restart_test::expect_restart_bitwise(
      restart_test::fs::absolute("checkpoint_runs/fem_taylor").string(),
      {"run", tb, "--solver", "fem", "--set", "discretisation.spacing=0.00128", "--set", "time.end=5e-6", "--set",
       "output.vtu_interval=1e-6"},
      31);  // of 62 steps: inside an output interval
}
