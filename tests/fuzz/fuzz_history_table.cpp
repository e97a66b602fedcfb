// libFuzzer harness of the CSV history reader (compare/history_table.h, read_history): a clean
// result or a CompareError; anything else is a bug (fuzz_common.h).
#include <cmath>

#include "compare/history_table.h"
#include "compare/series.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  static const std::string path = sphfem::fuzz::scratch_path(".csv");
  sphfem::fuzz::write_input(path, data, size);
  try {
    const auto t = sphfem::compare::read_history(path);
    // What the callers do with a table: every column by name, every row as long as the header.
    for (const auto& c : t.columns) {
      const auto v = t.column(c);
      if (v.size() != t.size()) std::abort();
    }
  } catch (const sphfem::compare::CompareError&) {
  } catch (const std::exception& e) {
    sphfem::fuzz::unexpected("fuzz_history_table", e);
  }
  return 0;
}
