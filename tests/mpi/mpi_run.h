// Helpers of the MPI tests (issue 14 item 4): run sphfem serially or under mpirun, read what it
// wrote. mpirun is started with --oversubscribe (3 and 4 ranks on a 2-core CI machine) and
// --bind-to none; the environment lets Open MPI run as root (CI containers) and sets one OpenMP
// thread per rank, so the serial reference and every rank run the same single-threaded sums.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace sphfem::mpitest {

inline void set_mpi_environment()
{
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  setenv("OMP_NUM_THREADS", "1", 1);
}

/// `sphfem ARGS` (ranks == 0: plain, no launcher) or `mpirun -np RANKS sphfem ARGS`; the exit code.
inline int run_sphfem(int ranks, const std::string& args, const std::string& log)
{
  set_mpi_environment();
  const std::string launcher =
      ranks > 0 ? fmt::format("{} -np {} --oversubscribe --bind-to none ", SPHFEM_MPIEXEC, ranks) : std::string();
  const std::string cmd = fmt::format("{}{} {} > {} 2>&1", launcher, SPHFEM_BINARY, args, log);
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + WTERMSIG(rc);
}

inline std::string read_text(const std::string& path)
{
  std::ifstream is(path, std::ios::binary);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

inline nlohmann::json read_summary(const std::string& dir, const std::string& solver)
{
  return nlohmann::json::parse(read_text(dir + "/summary.json")).at(solver);
}

/// history.csv as a header and rows of doubles.
struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::size_t column(const std::string& name) const
  {
    for (std::size_t i = 0; i < columns.size(); ++i)
      if (columns[i] == name) return i;
    throw std::runtime_error("no column " + name);
  }
};

inline Table read_table(const std::string& path)
{
  Table t;
  std::stringstream in(read_text(path));
  std::string line, item;
  std::getline(in, line);
  std::stringstream h(line);
  while (std::getline(h, item, ',')) t.columns.push_back(item);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream r(line);
    std::vector<double> row;
    while (std::getline(r, item, ',')) row.push_back(std::stod(item));
    t.rows.push_back(row);
  }
  return t;
}

}  // namespace sphfem::mpitest
