// history.csv: one row per output time, units in the column names (docs/outputs.md).
#pragma once

#include <string>
#include <vector>

namespace sphfem::io {

class StateArchive;

class HistoryWriter {
 public:
  HistoryWriter(std::string path, std::vector<std::string> columns);
  /// Appends a row (size must equal the number of columns).
  void add_row(const std::vector<double>& values);
  /// Rewrites the file atomically with all rows so far (rows are formatted once, when added).
  void flush() const;
  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<std::vector<double>>& rows() const { return rows_; }
  /// Saves or restores the rows so far (io/checkpoint.h): a restart rewrites history.csv from them.
  void checkpoint(StateArchive& ar);

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
  std::string text_;  ///< header + formatted rows
};

}  // namespace sphfem::io
