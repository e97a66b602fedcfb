// VTU frames (VTK XML unstructured grid, binary appended) plus a .pvd collection with the real
// times, readable in ParaView. Points are the nodes in id order; cells are the node set's hexes
// (3-D) or quads (2-D), so SPH and FE frames have identical topology; `node_id` is a point array.
//
// Under MPI (set_pieces with more than one rank, issue 14 item 3) each frame is a parallel VTK file:
// every rank writes its piece `prefix_NNNNN_R.vtu` (R = rank; VTK's own piece naming), then, after a
// barrier (every piece renamed into place), rank 0 writes `prefix_NNNNN.pvtu` naming the pieces and
// the .pvd collection lists the .pvtu files. A piece carries its cells' node-set ids as the cell
// array `cell_id`, so a reader (compare/series.h) merges the pieces into the serial frame exactly.
// Every file is written atomically (a temporary renamed into place): the .pvtu exists only once all
// its pieces do.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sphfem::io {

class StateArchive;

struct PointField {
  std::string name;
  int components = 1;          ///< 1, 3 or 9 (row-major 3x3 tensor)
  std::vector<double> values;  ///< components * n_points
};

struct Frame {
  std::vector<double> points;               ///< 3 * n_points (2-D: z = 0)
  std::vector<std::int64_t> node_id;        ///< n_points
  int nodes_per_cell = 8;                   ///< 8 (hex) or 4 (quad), lexicographic vertex order
  const std::vector<std::int32_t>* cells = nullptr;  ///< flat connectivity, optional
  /// The cells' node-set ids (a cell array `cell_id`, written when set: MPI pieces only).
  const std::vector<std::int64_t>* cell_id = nullptr;
  std::vector<PointField> fields;
};

/// Writes one frame to `path` atomically.
void write_vtu(const std::string& path, const Frame& frame);
/// The .pvtu text of a frame written as `pieces` (file names relative to the .pvtu) with the point
/// arrays of `frame` (any piece: all have the same arrays).
std::string pvtu_text(const Frame& frame, const std::vector<std::string>& pieces);

/// A time series under `directory`: frames `prefix_NNNNN.vtu` and `prefix.pvd`.
class VtuSeries {
 public:
  VtuSeries(std::string directory, std::string prefix);
  /// Writes the frame and rewrites the .pvd (atomically) so the series is readable at any time.
  /// With pieces: collective, `frame` is this rank's piece.
  void write(double time, const Frame& frame);
  /// Partitioned series: this is rank `rank` of `size` (> 1: pieces and a .pvtu per frame; rank 0
  /// alone writes the .pvtu and the .pvd).
  void set_pieces(int rank, int size);
  std::size_t size() const { return times_.size(); }
  /// Saves or restores the frames written so far (io/checkpoint.h): a restart continues the series.
  void checkpoint(StateArchive& ar);

 private:
  void write_collection() const;
  std::string directory_, prefix_;
  int rank_ = 0, size_ = 1;
  std::vector<double> times_;
  std::vector<std::string> files_;
};

}  // namespace sphfem::io
