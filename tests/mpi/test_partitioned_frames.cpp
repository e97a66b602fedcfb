// The TL-SPH solid's frames under mpirun (issue 14 item 3): one piece per rank and a .pvtu per frame,
// read back by compare exactly as the serial frames (partitioned_frames.h).
#include "partitioned_frames.h"

TEST(MpiFrames, SphCylinderPiecesOnTwoAndThreeRanksReadAsTheSerialFrames)
{
  sphfem::mpitest::check_partitioned_frames("sph");
}
