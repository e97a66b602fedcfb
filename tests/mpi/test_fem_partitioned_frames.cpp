// The FE reference's frames under mpirun (issue 14 item 3): one piece per rank (its owned cells and
// their vertices) and a .pvtu per frame, read back by compare exactly as the serial frames
// (partitioned_frames.h). Built only with deal.II (tests/mpi/CMakeLists.txt: test_fem*.cpp).
#include "partitioned_frames.h"

TEST(MpiFrames, FemCylinderPiecesOnTwoAndThreeRanksReadAsTheSerialFrames)
{
  sphfem::mpitest::check_partitioned_frames("fem");
}
