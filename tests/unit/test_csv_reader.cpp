// compare::read_history, the one CSV reader of the C++ code (issue 15 item 7): '#' comment lines
// before the header (the cases' reference data cite their source there), line numbers in errors
// that count them, and every cell a whole number (std::from_chars; std::stod read "1.5x" as 1.5).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "compare/history_table.h"
#include "compare/series.h"

using namespace sphfem;

TEST(CsvReader, CommentLinesBeforeTheHeaderAreSkipped)
{
  // cases/dam_break_2d/martin_moyce_1952.csv: four '#' lines, the header, then its first row
  // "1.125,0.849,1.245".
  const compare::HistoryTable t =
      compare::read_history(std::string(SPHFEM_SOURCE_DIR) + "/cases/dam_break_2d/martin_moyce_1952.csv");
  ASSERT_EQ(t.columns, (std::vector<std::string>{"series_a_inch", "T", "Z_over_a"}));
  ASSERT_GT(t.size(), 5u);
  EXPECT_EQ(t.rows[0], (std::vector<double>{1.125, 0.849, 1.245}));
}

TEST(CsvReader, ErrorLineNumbersCountTheCommentLines)
{
  const std::string path = "csv_reader_bad.csv";
  std::ofstream(path) << "# a comment\n# another\ntime_s,x_m\n0,1\n0.1,oops\n";
  try {
    compare::read_history(path);
    FAIL() << "no CompareError";
  } catch (const compare::CompareError& e) {
    EXPECT_EQ(std::string(e.what()), "csv_reader_bad.csv:5: column 2 'x_m': 'oops' is not a number");
  }
}

namespace {
/// The CompareError message of reading a two-column file whose one data row is `row`.
std::string error_of_row(const std::string& row)
{
  const std::string path = "csv_reader_cell.csv";
  std::ofstream(path) << "time_s,x_m\n" << row << "\n";
  try {
    compare::read_history(path);
  } catch (const compare::CompareError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(CsvReader, ACellMustBeAWholeNumber)
{
  // Each was accepted by std::stod (a prefix, or a throw of std::out_of_range past the reader's
  // CompareError contract); the message names the file, the line, the column number and name.
  EXPECT_EQ(error_of_row("0,1.5x"), "csv_reader_cell.csv:2: column 2 'x_m': '1.5x' is not a number");
  EXPECT_EQ(error_of_row("0,1e999"), "csv_reader_cell.csv:2: column 2 'x_m': '1e999' is not a number");
  EXPECT_EQ(error_of_row("0x1p3,1"), "csv_reader_cell.csv:2: column 1 'time_s': '0x1p3' is not a number");
  EXPECT_EQ(error_of_row("0,"), "csv_reader_cell.csv:2: 1 values for 2 columns");
  EXPECT_EQ(error_of_row("0, "), "csv_reader_cell.csv:2: column 2 'x_m': ' ' is not a number");
  EXPECT_EQ(error_of_row("0,+-1"), "csv_reader_cell.csv:2: column 2 'x_m': '+-1' is not a number");
}

TEST(CsvReader, ReadsWhatHistoryWriterWrites)
{
  // io::HistoryWriter writes "{:.12e}" and "nan" for a column a solver leaves undefined
  // (docs/outputs.md); blanks around a cell, a leading '+' and CRLF line ends are read too.
  const std::string path = "csv_reader_good.csv";
  std::ofstream(path) << "time_s,x_m,e_l2\r\n1.000000000000e-06,-2.270000000000e-04,nan\r\n 2 ,+3.5,-inf\r\n";
  const compare::HistoryTable t = compare::read_history(path);
  ASSERT_EQ(t.columns, (std::vector<std::string>{"time_s", "x_m", "e_l2"}));
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t.rows[0][0], 1e-6);
  EXPECT_EQ(t.rows[0][1], -2.27e-4);
  EXPECT_TRUE(std::isnan(t.rows[0][2]));
  EXPECT_EQ(t.rows[1][0], 2.0);
  EXPECT_EQ(t.rows[1][1], 3.5);
  EXPECT_EQ(t.rows[1][2], -std::numeric_limits<double>::infinity());
}
