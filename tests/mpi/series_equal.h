// A partitioned run's frames against the one-rank run's, read through compare/series.h (issue 14
// item 3): every frame of one solver's series merged from its pieces must be the serial frame in
// every bit (times, node ids, positions, cells, every point array). Used by the MPI identity tests
// (test_*.cpp) and by mpi_frames_equal (fem_compare_ranks.py).
#pragma once

#include <cstring>
#include <string>

#include <fmt/format.h>

#include "compare/series.h"

namespace sphfem::mpitest {

/// "" when `a` and `b` are the same frame bit for bit, else the first difference.
inline std::string frame_difference(const compare::Frame& a, const compare::Frame& b)
{
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
  };
  const std::string both = fmt::format("{} against {}", b.file, a.file);
  if (a.size() != b.size()) return fmt::format("{}: {} points against {}", both, b.size(), a.size());
  if (!same(a.node_id, b.node_id)) return both + ": other node ids";
  if (!same(a.points, b.points)) return both + ": other positions";
  if (a.nodes_per_cell != b.nodes_per_cell || !same(a.cells, b.cells)) return both + ": other cells";
  if (a.arrays.size() != b.arrays.size()) return both + ": other point arrays";
  for (const auto& [name, x] : a.arrays) {
    if (!b.has(name)) return fmt::format("{}: no point array '{}'", both, name);
    const auto& y = b.array(name);
    if (x.components != y.components || !same(x.values, y.values)) return fmt::format("{}: '{}' differs", both, name);
  }
  return "";
}

/// "" when RUN's series of `solver` (DIR/solver/frames/solver.pvd) has the frames of REF's, at the
/// same times, bit for bit; else the first difference. `frames` gets the number compared.
inline std::string series_difference(const std::string& ref, const std::string& run, const std::string& solver,
                                     std::size_t* frames = nullptr)
{
  const std::string pvd = fmt::format("/{0}/frames/{0}.pvd", solver);
  const compare::Series a = compare::read_pvd(ref + pvd), b = compare::read_pvd(run + pvd);
  if (a.size() != b.size()) return fmt::format("{}: {} frames against {}", run + pvd, b.size(), a.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a.times[k] != b.times[k]) return fmt::format("{}: frame {} at t = {} against {}", run + pvd, k, b.times[k], a.times[k]);
    const std::string d = frame_difference(a.read(k), b.read(k));
    if (!d.empty()) return d;
  }
  if (frames) *frames = a.size();
  return "";
}

}  // namespace sphfem::mpitest
