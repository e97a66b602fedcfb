// Run options and failure kinds common to both solvers.
#pragma once

#include <csignal>
#include <stdexcept>
#include <string>
#include <vector>

namespace sphfem {

struct RunOptions {
  std::string out_dir = "out";
  long max_steps = -1;  ///< stop after this many steps (smoke tests); -1: run to time.end
  int threads = 0;      ///< 0: OpenMP default
  bool quiet = false;   ///< no progress lines
  /// Checkpoints (io/checkpoint.h, issue 15 item 4): simulated time between them [s]; 0: none,
  /// except on a signal (below). --checkpoint-interval, else the case's output.checkpoint_interval.
  double checkpoint_interval = 0.0;
  /// Continue from out_dir/<solver>/checkpoint/state.bin instead of the initial state (--restart).
  bool restart = false;
  /// Set to the signal number by the SIGINT/SIGTERM handler (apps/cmd_run.cpp); the run loop reads
  /// it between steps and ends the run with a last frame, a checkpoint and status "interrupted".
  /// A pointer, so the flag is the executable's own when the solver lives in a plugin.
  const volatile std::sig_atomic_t* interrupt = nullptr;
  /// The case file's text and the --set overrides the scene was read from: a checkpoint stores them
  /// and a restart reads the scene again from them (io/run_checkpoint.h).
  std::string case_text;
  std::vector<std::string> overrides;
};

/// A run that went unstable (NaN/Inf, det F <= 0, energy blow-up): CLI exit code 3. The last good
/// output stays on disk; the message names step, time, particle/element and quantity.
class InstabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace sphfem
