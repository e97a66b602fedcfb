// Checkpoint / restart / interruption checks (issue 15 items 4, 5) shared by
// tests/regression/test_checkpoint_restart.cpp (SPH solid, fluid, refusals, signals) and
// fem_checkpoint_restart_test.cpp (FE): run the sphfem executable, stop and restart it, and compare
// every output of two run directories byte for byte (summary.json: every key but the timings).
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <cstring>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace restart_test {

namespace fs = std::filesystem;

inline std::string read_bytes(const std::string& path)
{
  std::ifstream is(path, std::ios::binary);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

/// Starts `sphfem args...` with stdout and stderr appended to `log`; returns the pid.
inline pid_t spawn(const std::vector<std::string>& args, const std::string& log)
{
  std::vector<std::string> full = {SPHFEM_BINARY};
  full.insert(full.end(), args.begin(), args.end());
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv;
    for (auto& a : full) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

/// Exit code of a spawned run (128 + signal when killed by one).
inline int wait_exit(pid_t pid)
{
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

inline int run(const std::vector<std::string>& args, const std::string& log)
{
  return wait_exit(spawn(args, log));
}

/// Lines of a file (0 when absent).
inline std::size_t line_count(const std::string& path)
{
  std::ifstream is(path);
  std::size_t n = 0;
  for (std::string line; std::getline(is, line);) ++n;
  return n;
}

/// Waits until `path` has at least `lines` lines or the process ended; true if it got there.
inline bool wait_for_lines(const std::string& path, std::size_t lines, pid_t pid, double timeout_s = 120.0)
{
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    if (line_count(path) >= lines) return true;
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// summary.json keys that measure the run (wall and CPU times, memory, machine, threads), not its
/// results: the only ones a restart may change.
inline bool is_timing_key(const std::string& k)
{
  static const std::vector<std::string> exact = {"wall_s",   "setup_s",        "step_s",  "step_cpu_s", "output_s",
                                                 "threads",  "peak_rss_bytes", "machine"};
  for (const auto& e : exact)
    if (k == e) return true;
  return k.rfind("ns_per", 0) == 0 || k.rfind("cpu_ns_per", 0) == 0;
}

/// Every file of run directory `a` equals its namesake in `b` byte for byte (checkpoint/ folders and
/// logs apart), `b` has no file `a` lacks, and summary.json agrees on every key but the timings.
inline void expect_same_outputs(const std::string& a, const std::string& b)
{
  std::map<std::string, std::string> fa, fb;
  auto collect = [](const std::string& root, std::map<std::string, std::string>& out) {
    for (const auto& e : fs::recursive_directory_iterator(root)) {
      if (!e.is_regular_file()) continue;
      const std::string rel = fs::relative(e.path(), root).string();
      if (rel.find("checkpoint/") != std::string::npos || rel == "summary.json" || rel.find(".log") != std::string::npos)
        continue;
      out[rel] = e.path().string();
    }
  };
  collect(a, fa);
  collect(b, fb);
  ASSERT_FALSE(fa.empty()) << a;
  for (const auto& [rel, path] : fa) {
    ASSERT_TRUE(fb.count(rel)) << b << " lacks " << rel;
    EXPECT_TRUE(read_bytes(path) == read_bytes(fb[rel])) << rel << " differs between " << a << " and " << b;
  }
  for (const auto& [rel, path] : fb) EXPECT_TRUE(fa.count(rel)) << b << " has " << rel << ", " << a << " has not";
  const auto sa = nlohmann::json::parse(read_bytes(a + "/summary.json"));
  const auto sb = nlohmann::json::parse(read_bytes(b + "/summary.json"));
  ASSERT_EQ(sa.size(), sb.size());
  for (const auto& [solver, ea] : sa.items()) {
    ASSERT_TRUE(sb.contains(solver)) << solver;
    const auto& eb = sb[solver];
    std::size_t compared = 0;
    for (const auto& [k, v] : ea.items()) {
      if (is_timing_key(k)) continue;
      ASSERT_TRUE(eb.contains(k)) << solver << "." << k;
      EXPECT_EQ(v, eb[k]) << solver << "." << k;  // JSON numbers: the doubles themselves (dumped to 17 digits)
      ++compared;
    }
    EXPECT_GT(compared, 20u) << solver;
  }
}

/// For 1 and 2 threads: the uninterrupted run into dir/whole_T, the run cut by --max-steps `stop`
/// with checkpoints on into dir/restart_T, continued with `sphfem run --restart`; each pair must be
/// equal. (The same thread count on both sides: the energy sums are OpenMP reductions, whose last
/// bits depend on the thread count.)
inline void expect_restart_bitwise(const std::string& dir, std::vector<std::string> run_args, long stop)
{
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string log = dir + "/runs.log";
  auto with = [&](std::vector<std::string> extra) {
    auto args = run_args;
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  };
  for (const std::string threads : {"1", "2"}) {
    const std::string whole = dir + "/whole_" + threads, part = dir + "/restart_" + threads;
    ASSERT_EQ(run(with({"--out", whole, "--threads", threads, "--quiet"}), log), 0) << read_bytes(log);
    ASSERT_EQ(run(with({"--out", part, "--threads", threads, "--quiet", "--max-steps", std::to_string(stop),
                        "--checkpoint-interval", "1e9"}),
                  log),
              0)
        << read_bytes(log);
    // A restart names the directory (and the solver); the case comes from the checkpoint.
    std::vector<std::string> restart = {"run", "--restart", part, "--threads", threads, "--quiet"};
    for (std::size_t i = 0; i + 1 < run_args.size(); ++i)
      if (run_args[i] == "--solver") restart.insert(restart.end(), {"--solver", run_args[i + 1]});
    ASSERT_EQ(run(restart, log), 0) << read_bytes(log);
    expect_same_outputs(whole, part);
  }
}

}  // namespace restart_test
