// libFuzzer harness of the PVD collection reader (compare/series.h, read_pvd): its regular
// expressions and the number parsing of the timestep attribute. The frames it lists are not read
// (that is VTK's XML parser, Debian's uninstrumented code). A clean result or a CompareError;
// anything else is a bug (fuzz_common.h).
#include <cmath>

#include "compare/series.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  static const std::string path = sphfem::fuzz::scratch_path(".pvd");
  sphfem::fuzz::write_input(path, data, size);
  try {
    const auto s = sphfem::compare::read_pvd(path);
    // A series read without error has one file per time and finite times (sphfem compare matches
    // frames by time: a NaN time makes nearest() meaningless).
    if (s.times.empty() || s.times.size() != s.files.size()) std::abort();
    for (double t : s.times)
      if (!std::isfinite(t)) {
        std::fprintf(stderr, "fuzz_pvd_series: a non-finite frame time was accepted\n");
        std::abort();
      }
    (void)s.nearest(s.times.back());
  } catch (const sphfem::compare::CompareError&) {
  } catch (const std::exception& e) {
    sphfem::fuzz::unexpected("fuzz_pvd_series", e);
  }
  return 0;
}
