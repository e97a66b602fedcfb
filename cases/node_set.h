// The one node set both solvers see (architecture.md): SPH particle i is FE vertex i.
//
// Builders produce structured hexahedral (3-D) or quadrilateral (2-D) meshes; the lumped nodal
// volume of node i is V_i = sum_e int_e N_i dV (row sum of the consistent volume matrix, with
// trilinear/bilinear N_i, integrated exactly by 2-point Gauss per direction), so that
// sum_i V_i is exactly the mesh volume and rho0 V_i is exactly the FE row-sum lumped mass.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace sphfem {

/// Boundary tags, a bit mask per node.
enum class NodeTag : std::uint32_t {
  none = 0,
  base = 1u << 0,     ///< the face at the lowest axial coordinate (cylinder y = 0, box y = y_min)
  top = 1u << 1,      ///< the face at the highest axial coordinate
  lateral = 1u << 2,  ///< the curved surface of a cylinder, the side faces of a box
  axis = 1u << 3,     ///< nodes on the cylinder axis (x = z = 0)
};

inline constexpr std::uint32_t tag_bit(NodeTag t) { return static_cast<std::uint32_t>(t); }

/// Parses a tag name ("base", "top", "lateral", "axis"); throws std::invalid_argument otherwise.
NodeTag parse_node_tag(const std::string& name);
const char* node_tag_name(NodeTag t);

template <int dim>
struct NodeSet {
  using Point = Eigen::Matrix<double, dim, 1>;
  static constexpr int nodes_per_cell = (dim == 3) ? 8 : 4;
  /// Cell vertices in deal.II's lexicographic order: x fastest, then y, then z.
  using Cell = std::array<std::int32_t, nodes_per_cell>;

  std::vector<Point> X;               ///< reference positions [m]
  std::vector<double> volume;         ///< lumped nodal volume [m^3]
  std::vector<std::uint32_t> tags;    ///< NodeTag bit masks
  std::vector<Cell> cells;            ///< hexahedra (3-D) / quadrilaterals (2-D)
  double min_edge_length = 0.0;       ///< smallest cell edge [m]: the length of the dt rule, Eq. (13)
  double mean_edge_length = 0.0;      ///< mean cell edge [m]

  std::size_t size() const { return X.size(); }
  bool has(std::size_t i, NodeTag t) const { return (tags[i] & tag_bit(t)) != 0; }
  double total_volume() const;

  /// Fills volume, min/mean edge length from X and cells; checks every cell has positive
  /// Jacobian at its Gauss points (throws std::runtime_error naming the cell otherwise).
  void finalise();
};

/// Cylinder of radius r and length L with its axis along +y, base at y = 0: a butterfly (O-grid)
/// cross-section in the x-z plane (a central square of half-width r/2 and four ring blocks) and
/// equal layers along the axis. Divisions are integers chosen so edges are close to `spacing`.
NodeSet<3> make_cylinder(double radius, double length, double spacing);

/// The integer divisions make_cylinder chooses, and the node and cell counts they give, without
/// building anything (the memory preflight, cases/memory_estimate.h): `square` divisions of the
/// central square's side (even, >= 2), `radial` ring layers, `axial` layers along y. Whole numbers
/// held as doubles, so that a spacing far too fine to build still gives its (huge) count instead of
/// an integer overflow.
struct CylinderDivisions {
  double square = 0, radial = 0, axial = 0;
  double section_nodes() const { return (square + 1) * (square + 1) + radial * 4 * square; }
  double section_cells() const { return square * square + radial * 4 * square; }
  double nodes() const { return section_nodes() * (axial + 1); }
  double cells() const { return section_cells() * axial; }
};
CylinderDivisions cylinder_divisions(double radius, double length, double spacing);

/// The divisions make_box chooses per direction: max(1, round(size / spacing)), whole numbers held
/// as doubles (as CylinderDivisions).
template <int dim>
std::array<double, dim> box_divisions(const Eigen::Matrix<double, dim, 1>& size, double spacing);

/// Box [origin, origin + size] with divisions round(size/spacing) (at least 1) per direction.
/// Tags: base (y = min), top (y = max), lateral (other faces).
template <int dim>
NodeSet<dim> make_box(const Eigen::Matrix<double, dim, 1>& origin, const Eigen::Matrix<double, dim, 1>& size,
                      double spacing);

/// Box with explicit divisions per direction.
template <int dim>
NodeSet<dim> make_box_divisions(const Eigen::Matrix<double, dim, 1>& origin,
                                const Eigen::Matrix<double, dim, 1>& size,
                                const std::array<int, dim>& divisions);

}  // namespace sphfem
