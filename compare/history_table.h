// history.csv read back: a header of column names (units in the names) and rows of numbers. The one
// CSV reader of the C++ code (the tests read through it too, tests/common/test_scenes.h); '#' lines
// before the header are comments (the reference data of the cases, e.g.
// cases/dam_break_2d/martin_moyce_1952.csv, cite their source there).
#pragma once

#include <string>
#include <vector>

namespace sphfem::compare {

struct HistoryTable {
  std::string file;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;

  bool has(const std::string& column) const;
  /// The column's values; throws CompareError naming the file and the columns it has.
  std::vector<double> column(const std::string& name) const;
  std::size_t size() const { return rows.size(); }
};

/// Reads a CSV file whose first line (after leading '#' comment lines) names the columns (throws
/// CompareError naming the file and line).
HistoryTable read_history(const std::string& path);

}  // namespace sphfem::compare
