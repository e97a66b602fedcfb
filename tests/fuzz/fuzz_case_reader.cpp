// libFuzzer harness of the case reader: TOML text -> validated Scene (cases/case_reader.h,
// cases/scene.h load_scene), as `sphfem run/describe` reads a case.
//
// Leading lines "#!set section.key=value" (TOML comments, so every input is also a case file) are
// passed as --set overrides, which exercises their own parser (apply_override).
//
// Contract: a validated Scene or a CaseError (exit code 2); anything else is a bug. A scene that was
// accepted must also be accepted again from its own case.resolved.toml (io/solid_recorder.cpp writes
// it next to every output as the record of what ran): the resolved table, printed and read back.
#include <sstream>
#include <vector>

#include "cases/scene.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  const std::string tag = "#!set ";
  for (std::size_t at = 0; text.compare(at, tag.size(), tag) == 0;) {
    const std::size_t end = text.find('\n', at);
    overrides.push_back(text.substr(at + tag.size(), end == std::string::npos ? std::string::npos : end - at - tag.size()));
    if (end == std::string::npos) break;
    at = end + 1;
  }
  sphfem::Scene scene;
  try {
    sphfem::CaseReader reader = sphfem::CaseReader::from_string(text, "fuzz.toml", overrides);
    scene = sphfem::load_scene(reader);
  } catch (const sphfem::CaseError&) {
    return 0;
  } catch (const std::exception& e) {
    sphfem::fuzz::unexpected("fuzz_case_reader", e);
  }
  std::ostringstream os;
  os << scene.resolved << "\n";
  try {
    sphfem::CaseReader again = sphfem::CaseReader::from_string(os.str(), "fuzz.resolved.toml");
    (void)sphfem::load_scene(again);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_case_reader: the accepted case's resolved table is rejected: %s\n--- resolved:\n%s\n",
                 e.what(), os.str().c_str());
    std::abort();
  }
  return 0;
}
