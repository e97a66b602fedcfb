// Shared pieces of the `sphfem score` tests (tests/verification/test_score.cpp, test_fluid_score.cpp):
// running the executable, reading its JSON, and editing a CSV result set into a bad one.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace sphfem::test {

inline int sh(const std::string& cmd) { return WEXITSTATUS(std::system(cmd.c_str())); }

inline std::string slurp(const std::filesystem::path& p)
{
  std::ifstream is(p);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

inline nlohmann::json load_json(const std::filesystem::path& p) { return nlohmann::json::parse(slurp(p)); }

/// A directory of its own for one test process: ctest runs each test of a suite in its own
/// process, two at a time, and a shared directory was removed by one while the other used it.
inline std::filesystem::path process_dir(const std::string& stem)
{
  const auto dir = std::filesystem::absolute(fmt::format("{}_{}", stem, static_cast<long>(::getpid())));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Writes a copy of the CSV result set with `edit` applied to each data line (fields split at ',';
/// a line is dropped when `edit` returns false).
inline void edited_csv(const std::string& from, const std::filesystem::path& to,
                       const std::function<bool(std::vector<std::string>&)>& edit)
{
  std::ifstream is(from);
  std::ofstream os(to);
  std::string line;
  std::getline(is, line);
  os << line << "\n";
  while (std::getline(is, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (!edit(f)) continue;
    for (std::size_t k = 0; k < f.size(); ++k) os << (k ? "," : "") << f[k];
    os << "\n";
  }
}

/// The synthetic external result sets of our run DIR/run in every accepted format, DIR/ext_<format>
/// (sphfem score --synthetic, jitter j of the spacing; the log appended to DIR/log).
inline void make_synthetic_sets(const std::filesystem::path& dir, double jitter)
{
  for (const char* f : {"vtp", "vtu", "csv"})
    ASSERT_EQ(sh(fmt::format("{0} score --synthetic {1}/run --format {2} --jitter {3} --label synthetic_{2} --out "
                             "{1}/ext_{2} >> {1}/log",
                             SPHFEM_BINARY, dir.string(), f, jitter)),
              0)
        << f;
}

/// A bad or partial result set made from a good CSV one, and what the refusal must say.
struct BadInput {
  const char* name;
  std::function<bool(std::vector<std::string>&)> edit;
  const char* message;
};

/// Each bad set scored with `score_args` ("CASE {csv} --reference ..."; {csv} replaced) must exit 2
/// with its message on stderr.
inline void expect_refused(const std::filesystem::path& dir, const std::string& good_csv,
                           const std::vector<BadInput>& cases, const std::string& score_args)
{
  for (const auto& b : cases) {
    const auto csv = dir / fmt::format("bad_{}.csv", b.name);
    edited_csv(good_csv, csv, b.edit);
    const std::string err = (dir / fmt::format("bad_{}.err", b.name)).string();
    std::string args = score_args;
    args.replace(args.find("{csv}"), 5, csv.string());
    EXPECT_EQ(sh(fmt::format("{} score {} --out {}/bad > /dev/null 2> {}", SPHFEM_BINARY, args, dir.string(), err)), 2)
        << b.name;
    EXPECT_NE(slurp(err).find(b.message), std::string::npos) << b.name << ": " << slurp(err);
  }
}

/// The CSV fields of a result set (time_s,id,x_m,y_m,z_m,...) scaled into millimetres.
inline bool to_millimetres(std::vector<std::string>& f)
{
  for (int c = 2; c < 5; ++c) f[c] = fmt::format("{:.10e}", 1000 * std::stod(f[c]));
  return true;
}

}  // namespace sphfem::test
