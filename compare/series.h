// Reading one solver's VTU/PVD series back (the schema io/solid_recorder.h writes): a .pvd
// collection parsed for its times and files, each .vtu read through vtkXMLUnstructuredGridReader;
// a partitioned run's .pvtu frames (one piece per MPI rank) read as the serial frame (read_vtu).
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

class vtkPointSet;

namespace sphfem::compare {

/// A comparison that cannot be made (missing file or array, node sets that do not match): the
/// message names the file(s) and the first offending node / key.
class CompareError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A point array of a frame: `components` values per point (1, 3, or 9 = row-major 3x3).
struct PointArray {
  int components = 1;
  std::vector<double> values;
  /// The Euclidean (vector) / Frobenius (tensor) norm of point i's value.
  double magnitude(std::size_t i) const;
};

/// One VTU frame.
struct Frame {
  std::string file;
  double time = 0.0;
  std::vector<Eigen::Vector3d> points;  ///< current positions [m], in file order
  std::vector<std::int64_t> node_id;    ///< the `node_id` point array
  /// Cells in VTK vertex order (hexahedra: 8, quads: 4); empty when the file has vertex cells only.
  int nodes_per_cell = 0;
  std::vector<std::int64_t> cells;
  std::map<std::string, PointArray> arrays;  ///< every point array except node_id

  std::size_t size() const { return points.size(); }
  bool has(const std::string& name) const { return arrays.count(name) != 0; }
  /// The named array; throws CompareError naming the file and the arrays it has.
  const PointArray& array(const std::string& name) const;
};

/// Reads a frame: a .vtu file, or a partitioned run's .pvtu (io/vtu_series.h) whose pieces are merged
/// into the serial frame: points in node_id order with a node shared by pieces once, cells in
/// `cell_id` order. Throws CompareError naming the file when it cannot be read or lacks node_id, when a
/// piece is missing, or when a node's copies in two pieces differ in any bit.
Frame read_vtu(const std::string& path, double time = 0.0);

/// The points of a VTK point set (a vtkUnstructuredGrid or vtkPolyData) into f.points, its point
/// array `id_array` (which it must have) rounded into f.node_id, and every other point array into
/// f.arrays: what read_vtu and sphfem score's reader (compare/score.cpp) share.
void read_point_set(vtkPointSet* ps, const std::string& id_array, Frame& f);

/// A .pvd collection: frame times [s] and the paths of their files.
struct Series {
  std::string pvd;
  std::vector<double> times;
  std::vector<std::string> files;

  std::size_t size() const { return times.size(); }
  /// Index of the frame closest in time to t.
  std::size_t nearest(double t) const;
  Frame read(std::size_t i) const { return read_vtu(files.at(i), times.at(i)); }
};

/// Parses a .pvd collection (throws CompareError naming the file when it is missing or empty).
Series read_pvd(const std::string& path);

}  // namespace sphfem::compare
