// compare::read_history, the one CSV reader of the C++ code (issue 15 item 7): '#' comment lines
// before the header (the cases' reference data cite their source there), line numbers in errors
// that count them.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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
    EXPECT_EQ(std::string(e.what()), "csv_reader_bad.csv:5: column 'x_m': 'oops' is not a number");
  }
}
