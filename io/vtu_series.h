// VTU frames (VTK XML unstructured grid, binary appended) plus a .pvd collection with the real
// times, readable in ParaView. Points are the nodes in id order; cells are the node set's hexes
// (3-D) or quads (2-D), so SPH and FE frames have identical topology; `node_id` is a point array.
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
  std::vector<PointField> fields;
};

/// Writes one frame to `path` atomically.
void write_vtu(const std::string& path, const Frame& frame);

/// A time series under `directory`: frames `prefix_NNNNN.vtu` and `prefix.pvd`.
class VtuSeries {
 public:
  VtuSeries(std::string directory, std::string prefix);
  /// Writes the frame and rewrites the .pvd (atomically) so the series is readable at any time.
  void write(double time, const Frame& frame);
  std::size_t size() const { return times_.size(); }
  /// Saves or restores the frames written so far (io/checkpoint.h): a restart continues the series.
  void checkpoint(StateArchive& ar);

 private:
  void write_collection() const;
  std::string directory_, prefix_;
  std::vector<double> times_;
  std::vector<std::string> files_;
};

}  // namespace sphfem::io
