#include "compare/history_table.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "compare/series.h"

namespace sphfem::compare {

namespace {
std::vector<std::string> split(const std::string& line)
{
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}

/// One cell as a number: the whole cell (blanks around it allowed) in the form std::from_chars
/// reads ("1.5e-3", "-2", and "nan", "inf", "-inf" as HistoryWriter writes them for columns a
/// solver leaves undefined, docs/outputs.md). std::stod, used before, read "1.5x" as 1.5 and
/// threw std::out_of_range on "1e999" (tests/unit/test_readers_fuzzed.cpp).
bool parse_cell(const std::string& cell, double& value)
{
  const char* first = cell.data();
  const char* last = first + cell.size();
  while (first < last && (*first == ' ' || *first == '\t')) ++first;
  while (last > first && (last[-1] == ' ' || last[-1] == '\t')) --last;
  if (first < last && *first == '+') {  // from_chars takes no '+'; "+-1" and "++1" stay errors
    ++first;
    if (first < last && (*first == '+' || *first == '-')) return false;
  }
  if (first == last) return false;
  const auto [end, err] = std::from_chars(first, last, value);
  return err == std::errc() && end == last;
}
}  // namespace

bool HistoryTable::has(const std::string& c) const { return std::find(columns.begin(), columns.end(), c) != columns.end(); }

std::vector<double> HistoryTable::column(const std::string& name) const
{
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end())
    throw CompareError(fmt::format("{}: no column '{}' (it has: {})", file, name, fmt::join(columns, ", ")));
  const std::size_t c = static_cast<std::size_t>(it - columns.begin());
  std::vector<double> v(rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r) v[r] = rows[r][c];
  return v;
}

HistoryTable read_history(const std::string& path)
{
  std::ifstream is(path);
  if (!is) throw CompareError(fmt::format("{}: no such file", path));
  HistoryTable t;
  t.file = path;
  std::string line;
  long n = 1;
  bool header = false;
  while ((header = static_cast<bool>(std::getline(is, line))) && !line.empty() && line[0] == '#') ++n;
  if (!header) throw CompareError(fmt::format("{}: empty file", path));
  if (!line.empty() && line.back() == '\r') line.pop_back();
  t.columns = split(line);
  for (++n; std::getline(is, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();  // a CRLF file
    if (line.empty()) continue;
    const auto cells = split(line);
    if (cells.size() != t.columns.size())
      throw CompareError(fmt::format("{}:{}: {} values for {} columns", path, n, cells.size(), t.columns.size()));
    std::vector<double> row(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c)
      if (!parse_cell(cells[c], row[c]))
        throw CompareError(fmt::format("{}:{}: column {} '{}': '{}' is not a number", path, n, c + 1, t.columns[c],
                                       cells[c]));
    t.rows.push_back(std::move(row));
  }
  return t;
}

}  // namespace sphfem::compare
