// libFuzzer harness of the tolerances reader (compare/tolerances.h, read_tolerances, which parses
// through parse_toml_file) and of evaluate() on what it accepted. A clean result or a CompareError;
// anything else is a bug (fuzz_common.h).
#include <nlohmann/json.hpp>

#include "compare/series.h"
#include "compare/tolerances.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  static const std::string path = sphfem::fuzz::scratch_path(".toml");
  sphfem::fuzz::write_input(path, data, size);
  try {
    const auto t = sphfem::compare::read_tolerances(path);
    // Evaluated as sphfem compare does: against a scalar set that has every metric at 0.
    nlohmann::json scalars = nlohmann::json::object();
    for (const auto& e : t.entries) scalars[e.metric] = 0.0;
    for (const char* scope : {"compare", "convergence", "regression"}) {
      const auto checks = sphfem::compare::evaluate(t, scalars, scope, t.ci_spacing.value_or(0.0));
      (void)sphfem::compare::all_pass(checks);
    }
  } catch (const sphfem::compare::CompareError&) {
  } catch (const std::exception& e) {
    sphfem::fuzz::unexpected("fuzz_tolerances", e);
  }
  return 0;
}
