// Helpers for tests: scenes from TOML text, reading history.csv (through compare's reader, the one
// CSV reader of the C++ code: compare/history_table.h).
#pragma once

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cases/scene.h"
#include "compare/history_table.h"

namespace sphfem::test_support {

inline Scene scene_from_toml(const std::string& text, const std::vector<std::string>& overrides = {})
{
  CaseReader r = CaseReader::from_string(text, "test.toml", overrides);
  return load_scene(r);
}

/// A small elastic box; dimension 2 or 3, free unless `fixed` is given.
inline std::string elastic_box_toml(int dim, double spacing, const std::string& extra = "")
{
  std::ostringstream os;
  os << "[case]\nname = \"box\"\ndimension = " << dim << "\n"
     << "[geometry]\nshape = \"box\"\nsize = [0.2, 1.0, 0.2]\n"
     << "[discretisation]\nspacing = " << spacing << "\n"
     << "[material]\nmodel = \"neo_hookean\"\ndensity = 1100.0\nshear_modulus = 0.3571e6\nbulk_modulus = 1.67e6\n"
     << "[time]\nend = 1.0\ncourant = 0.3\n"
     << "[output]\ninterval = 0.01\nvtu = false\nprogress_every = 1000000\n"
     << extra;
  return os.str();
}

/// A CSV file whose first line names the columns (history.csv): columns, rows, column(name).
/// Throws compare::CompareError naming the file, the line or the missing column.
inline compare::HistoryTable read_csv(const std::string& path) { return compare::read_history(path); }

}  // namespace sphfem::test_support
