// The reader of partitioned frames (issue 14 item 3; compare/series.h read_vtu on a .pvtu): pieces
// as io::VtuSeries writes them under MPI (io/vtu_series.h) merge into the frame a serial run writes.
// Two hexahedra of a 3 x 2 x 2 node grid share a face of 4 nodes: written whole, and as two pieces
// of one cell each (the shared face in both), the merged pieces must be the whole frame in every bit,
// with the 4 shared nodes counted once (12 points, not 16), whatever the order of the pieces.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "compare/series.h"
#include "io/atomic_file.h"
#include "io/vtu_series.h"
#include "tests/mpi/series_equal.h"

using namespace sphfem;

namespace {

namespace fs = std::filesystem;

/// Node (i, j, k) of the grid has id i + 3 j + 6 k; cell c spans i = c..c+1 (lexicographic vertices).
std::vector<std::int32_t> cell_vertices(int c)
{
  std::vector<std::int32_t> v;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) v.push_back((c + i) + 3 * j + 6 * k);
  return v;
}

/// The frame of `nodes` (ids) with `cells` (flat, indices into nodes): positions and a velocity
/// that differ per node.
io::Frame frame_of(const std::vector<std::int32_t>& nodes, const std::vector<std::int32_t>* cells,
                   const std::vector<std::int64_t>* cell_id)
{
  io::Frame f;
  io::PointField vel{"velocity", 3, {}};
  for (std::int32_t a : nodes) {
    const double x[3] = {0.1 * (a % 3), 0.2 * ((a / 3) % 2), 0.3 * (a / 6)};
    for (double c : x) f.points.push_back(c + 1e-3 * std::sin(a));
    for (int d = 0; d < 3; ++d) vel.values.push_back(std::cos(a + d) / 3.0);
    f.node_id.push_back(a);
  }
  f.fields.push_back(vel);
  f.nodes_per_cell = 8;
  f.cells = cells;
  f.cell_id = cell_id;
  return f;
}

struct Pieces {
  std::string dir, whole, pvtu;
};

/// The whole frame and the two pieces (`reversed`: the .pvtu names cell 1's piece first).
Pieces write_pieces(const std::string& name, bool reversed)
{
  Pieces p;
  p.dir = (fs::temp_directory_path() / ("sphfem_pvtu_" + name)).string();
  fs::remove_all(p.dir);
  io::make_directories(p.dir);
  std::vector<std::int32_t> all(12), cells = cell_vertices(0), c1 = cell_vertices(1);
  for (int a = 0; a < 12; ++a) all[a] = a;
  cells.insert(cells.end(), c1.begin(), c1.end());
  p.whole = p.dir + "/whole.vtu";
  io::write_vtu(p.whole, frame_of(all, &cells, nullptr));
  std::vector<std::string> names;
  for (int c = 0; c < 2; ++c) {
    const std::vector<std::int32_t> nodes = cell_vertices(c);  // increasing: the piece's own order
    std::vector<std::int32_t> local(8);
    for (int v = 0; v < 8; ++v) local[v] = v;
    const std::vector<std::int64_t> id = {c};
    const std::string file = "piece_" + std::to_string(c) + ".vtu";
    io::write_vtu(p.dir + "/" + file, frame_of(nodes, &local, &id));
    names.push_back(file);
  }
  if (reversed) std::swap(names[0], names[1]);
  std::vector<std::int64_t> any_id = {0};
  p.pvtu = p.dir + "/frame.pvtu";
  io::write_text_atomic(p.pvtu, io::pvtu_text(frame_of({0}, nullptr, &any_id), names));
  return p;
}

}  // namespace

TEST(PvtuReader, MergesPiecesIntoTheSerialFrameCountingSharedNodesOnce)
{
  for (bool reversed : {false, true}) {
    const Pieces p = write_pieces(reversed ? "reversed" : "ordered", reversed);
    const compare::Frame whole = compare::read_vtu(p.whole, 0.5), merged = compare::read_vtu(p.pvtu, 0.5);
    EXPECT_EQ(merged.size(), 12u);  // 2 x 8 piece points, the 4 of the shared face once
    EXPECT_EQ(merged.cells.size(), 16u);
    EXPECT_EQ(merged.nodes_per_cell, 8);
    compare::Frame same_name = merged;
    same_name.file = whole.file;
    EXPECT_EQ(mpitest::frame_difference(whole, same_name), "") << (reversed ? "reversed" : "ordered");
    EXPECT_EQ(merged.file, p.pvtu);
  }
}

TEST(PvtuReader, AMissingPieceIsAnErrorNamingIt)
{
  const Pieces p = write_pieces("missing", false);
  fs::remove(p.dir + "/piece_1.vtu");
  try {
    compare::read_vtu(p.pvtu);
    ADD_FAILURE() << "no error for a missing piece";
  } catch (const compare::CompareError& e) {
    EXPECT_NE(std::string(e.what()).find("'" + p.dir + "/piece_1.vtu', is missing"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(p.pvtu), std::string::npos) << e.what();
  }
}

TEST(PvtuReader, CopiesOfASharedNodeThatDifferAreAnError)
{
  // Piece 1 rewritten with shared node 1 (on the face x = 0.1) moved by one ulp in velocity.
  const Pieces p = write_pieces("disagree", false);
  const std::vector<std::int32_t> nodes = cell_vertices(1);
  std::vector<std::int32_t> local(8);
  for (int v = 0; v < 8; ++v) local[v] = v;
  const std::vector<std::int64_t> id = {1};
  io::Frame f = frame_of(nodes, &local, &id);
  ASSERT_EQ(f.node_id[0], 1);
  f.fields[0].values[0] = std::nextafter(f.fields[0].values[0], 1e300);
  io::write_vtu(p.dir + "/piece_1.vtu", f);
  try {
    compare::read_vtu(p.pvtu);
    ADD_FAILURE() << "no error for copies that differ";
  } catch (const compare::CompareError& e) {
    EXPECT_NE(std::string(e.what()).find("node_id 1 differs between its pieces"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("velocity"), std::string::npos) << e.what();
  }
}
