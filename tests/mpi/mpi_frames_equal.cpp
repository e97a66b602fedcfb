// mpi_frames_equal REF_DIR RUN_DIR SOLVER: exit 0 when RUN's VTU series of SOLVER (a partitioned run's
// .pvtu frames, or serial .vtu frames) is REF's bit for bit through the compare reader
// (series_equal.h), 1 with the first difference, 2 when a series cannot be read. For
// fem_compare_ranks.py (the FE identity tests of fem_mpi_tests.cmake).
#include <cstdio>

#include "series_equal.h"

int main(int argc, char** argv)
{
  if (argc != 4) {
    std::fprintf(stderr, "usage: mpi_frames_equal REF_DIR RUN_DIR SOLVER\n");
    return 2;
  }
  try {
    std::size_t frames = 0;
    const std::string d = sphfem::mpitest::series_difference(argv[1], argv[2], argv[3], &frames);
    if (!d.empty()) {
      std::printf("frames differ: %s\n", d.c_str());
      return 1;
    }
    std::printf("frames: %zu of %s bitwise those of %s (through the compare reader)\n", frames, argv[2], argv[1]);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mpi_frames_equal: %s\n", e.what());
    return 2;
  }
}
