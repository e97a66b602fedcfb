#include "cases/node_set.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace sphfem {

NodeTag parse_node_tag(const std::string& name)
{
  if (name == "base") return NodeTag::base;
  if (name == "top") return NodeTag::top;
  if (name == "lateral") return NodeTag::lateral;
  if (name == "axis") return NodeTag::axis;
  throw std::invalid_argument(fmt::format("unknown node tag '{}' (expected base, top, lateral or axis)", name));
}

const char* node_tag_name(NodeTag t)
{
  switch (t) {
    case NodeTag::base: return "base";
    case NodeTag::top: return "top";
    case NodeTag::lateral: return "lateral";
    case NodeTag::axis: return "axis";
    default: return "none";
  }
}

template <int dim>
double NodeSet<dim>::total_volume() const
{
  double v = 0.0;
  for (double vi : volume) v += vi;
  return v;
}

namespace {

// Reference coordinates of the lexicographic vertices of [-1,1]^dim.
template <int dim>
double ref_coord(int vertex, int direction)
{
  return ((vertex >> direction) & 1) ? 1.0 : -1.0;
}

}  // namespace

template <int dim>
void NodeSet<dim>::finalise()
{
  constexpr int nv = nodes_per_cell;
  volume.assign(X.size(), 0.0);
  const double g = 1.0 / std::sqrt(3.0);  // 2-point Gauss abscissa; weights 1
  double min_edge = std::numeric_limits<double>::infinity();
  double sum_edge = 0.0;
  std::size_t n_edges = 0;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const Cell& cell = cells[c];
    for (int q = 0; q < nv; ++q) {
      std::array<double, dim> xi;
      for (int d = 0; d < dim; ++d) xi[d] = g * ref_coord<dim>(q, d);
      Eigen::Matrix<double, dim, dim> J = Eigen::Matrix<double, dim, dim>::Zero();
      std::array<double, nv> N;
      for (int v = 0; v < nv; ++v) {
        double Nv = 1.0;
        Eigen::Matrix<double, dim, 1> dN;
        for (int d = 0; d < dim; ++d) Nv *= 0.5 * (1.0 + ref_coord<dim>(v, d) * xi[d]);
        for (int d = 0; d < dim; ++d) {
          double dv = 0.5 * ref_coord<dim>(v, d);
          for (int e = 0; e < dim; ++e)
            if (e != d) dv *= 0.5 * (1.0 + ref_coord<dim>(v, e) * xi[e]);
          dN[d] = dv;
        }
        N[v] = Nv;
        J += X[cell[v]] * dN.transpose();
      }
      const double detJ = J.determinant();
      if (!(detJ > 0.0))
        throw std::runtime_error(fmt::format("node set: cell {} has non-positive Jacobian {:.3e} at a Gauss point "
                                             "(inverted or wrongly ordered vertices)", c, detJ));
      for (int v = 0; v < nv; ++v) volume[cell[v]] += N[v] * detJ;
    }
    // Edges of the lexicographic cell: pairs of vertices that differ in one bit.
    for (int v = 0; v < nv; ++v)
      for (int d = 0; d < dim; ++d)
        if (!((v >> d) & 1)) {
          const double len = (X[cell[v | (1 << d)]] - X[cell[v]]).norm();
          min_edge = std::min(min_edge, len);
          sum_edge += len;
          ++n_edges;
        }
  }
  min_edge_length = min_edge;
  mean_edge_length = n_edges ? sum_edge / n_edges : 0.0;
  for (std::size_t i = 0; i < X.size(); ++i)
    if (!(volume[i] > 0.0))
      throw std::runtime_error(fmt::format("node set: node {} belongs to no cell (zero volume)", i));
}

CylinderDivisions cylinder_divisions(double radius, double length, double spacing)
{
  if (!(radius > 0.0) || !(length > 0.0) || !(spacing > 0.0))
    throw std::invalid_argument("make_cylinder: radius, length and spacing must be positive");
  const double s = 0.5 * radius;  // half-width of the central square
  CylinderDivisions d;
  // n divisions of the square side (even, so that the axis is a node line), m radial divisions.
  d.square = std::max(2.0, std::round(2.0 * s / spacing));
  if (std::fmod(d.square, 2.0) != 0.0) d.square += 1.0;
  d.radial = std::max(1.0, std::round((radius - s) / spacing));
  d.axial = std::max(1.0, std::round(length / spacing));
  return d;
}

template <int dim>
std::array<double, dim> box_divisions(const Eigen::Matrix<double, dim, 1>& size, double spacing)
{
  if (!(spacing > 0.0)) throw std::invalid_argument("make_box: spacing must be positive");
  std::array<double, dim> div;
  for (int d = 0; d < dim; ++d) div[d] = std::max(1.0, std::round(size[d] / spacing));
  return div;
}

NodeSet<3> make_cylinder(double radius, double length, double spacing)
{
  const CylinderDivisions div = cylinder_divisions(radius, length, spacing);
  const double s = 0.5 * radius;  // half-width of the central square
  const int n = static_cast<int>(div.square), m = static_cast<int>(div.radial), nl = static_cast<int>(div.axial);
  const int perim = 4 * n;
  const int n_inner = (n + 1) * (n + 1);
  const int n_section = n_inner + m * perim;

  // Cross-section (x, z) coordinates and section-local tags.
  std::vector<Eigen::Vector2d> sec(n_section);
  std::vector<bool> on_circle(n_section, false), on_axis(n_section, false);
  auto inner = [n](int i, int j) { return i + (n + 1) * j; };
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      sec[inner(i, j)] = {-s + 2.0 * s * i / n, -s + 2.0 * s * j / n};
      on_axis[inner(i, j)] = (2 * i == n && 2 * j == n);
    }
  // Square perimeter node p (counter-clockwise from the corner (s, -s)) -> inner grid index.
  auto perimeter = [&](int p) {
    const int side = p / n, t = p % n;
    switch (side) {
      case 0: return inner(n, t);
      case 1: return inner(n - t, n);
      case 2: return inner(0, n - t);
      default: return inner(t, 0);
    }
  };
  auto ring = [&](int k, int p) { return k == 0 ? perimeter(p % perim) : n_inner + (k - 1) * perim + (p % perim); };
  const double pi = std::acos(-1.0);
  for (int k = 1; k <= m; ++k)
    for (int p = 0; p < perim; ++p) {
      // Equal angles on the circle, aligned with the square's corners at 45 degrees.
      const double theta = -0.25 * pi + p * (0.5 * pi / n);
      const Eigen::Vector2d c = radius * Eigen::Vector2d(std::cos(theta), std::sin(theta));
      const Eigen::Vector2d q = sec[perimeter(p)];
      const double t = static_cast<double>(k) / m;
      sec[ring(k, p)] = (1.0 - t) * q + t * c;
      on_circle[ring(k, p)] = (k == m);
    }
  // Section quads, vertices counter-clockwise in the (x, z) plane.
  std::vector<std::array<int, 4>> quads;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) quads.push_back({inner(i, j), inner(i + 1, j), inner(i + 1, j + 1), inner(i, j + 1)});
  for (int k = 0; k < m; ++k)
    for (int p = 0; p < perim; ++p)
      quads.push_back({ring(k, p), ring(k + 1, p), ring(k + 1, p + 1), ring(k, p + 1)});

  NodeSet<3> ns;
  const std::size_t n_nodes = static_cast<std::size_t>(n_section) * (nl + 1);
  ns.X.resize(n_nodes);
  ns.tags.assign(n_nodes, 0u);
  for (int l = 0; l <= nl; ++l) {
    const double y = length * l / nl;
    for (int i = 0; i < n_section; ++i) {
      const std::size_t id = static_cast<std::size_t>(l) * n_section + i;
      ns.X[id] = {sec[i].x(), y, sec[i].y()};
      if (l == 0) ns.tags[id] |= tag_bit(NodeTag::base);
      if (l == nl) ns.tags[id] |= tag_bit(NodeTag::top);
      if (on_circle[i]) ns.tags[id] |= tag_bit(NodeTag::lateral);
      if (on_axis[i]) ns.tags[id] |= tag_bit(NodeTag::axis);
    }
  }
  // Hex in deal.II lexicographic order: xi = q0 -> q1 (x, or radially outward), eta = axial (+y),
  // zeta = q0 -> q3 (z, or counter-clockwise in the (x, z) plane). (xi, eta, zeta) ~ (x, y, z) is
  // right-handed; finalise() verifies det J > 0 at every Gauss point.
  for (int l = 0; l < nl; ++l)
    for (const auto& q : quads) {
      const std::int32_t b = l * n_section, t = (l + 1) * n_section;
      ns.cells.push_back({b + q[0], b + q[1], t + q[0], t + q[1], b + q[3], b + q[2], t + q[3], t + q[2]});
    }
  ns.finalise();
  return ns;
}

template <int dim>
NodeSet<dim> make_box_divisions(const Eigen::Matrix<double, dim, 1>& origin,
                                const Eigen::Matrix<double, dim, 1>& size, const std::array<int, dim>& div)
{
  NodeSet<dim> ns;
  std::array<int, dim> np;
  std::size_t n_nodes = 1;
  for (int d = 0; d < dim; ++d) {
    if (div[d] < 1 || !(size[d] > 0.0)) throw std::invalid_argument("make_box: sizes and divisions must be positive");
    np[d] = div[d] + 1;
    n_nodes *= np[d];
  }
  ns.X.resize(n_nodes);
  ns.tags.assign(n_nodes, 0u);
  auto index = [&](const std::array<int, dim>& ijk) {
    std::size_t id = 0;
    for (int d = dim - 1; d >= 0; --d) id = id * np[d] + ijk[d];
    return static_cast<std::int32_t>(id);
  };
  std::array<int, dim> ijk{};
  for (std::size_t id = 0; id < n_nodes; ++id) {
    std::size_t r = id;
    for (int d = 0; d < dim; ++d) {
      ijk[d] = static_cast<int>(r % np[d]);
      r /= np[d];
    }
    for (int d = 0; d < dim; ++d) ns.X[id][d] = origin[d] + size[d] * ijk[d] / div[d];
    std::uint32_t tag = 0;
    if (ijk[1] == 0) tag |= tag_bit(NodeTag::base);
    if (ijk[1] == div[1]) tag |= tag_bit(NodeTag::top);
    for (int d = 0; d < dim; ++d)
      if (d != 1 && (ijk[d] == 0 || ijk[d] == div[d])) tag |= tag_bit(NodeTag::lateral);
    ns.tags[id] = tag;
  }
  const std::size_t n_cells = [&] {
    std::size_t c = 1;
    for (int d = 0; d < dim; ++d) c *= div[d];
    return c;
  }();
  ns.cells.reserve(n_cells);
  for (std::size_t c = 0; c < n_cells; ++c) {
    std::size_t r = c;
    std::array<int, dim> base;
    for (int d = 0; d < dim; ++d) {
      base[d] = static_cast<int>(r % div[d]);
      r /= div[d];
    }
    typename NodeSet<dim>::Cell cell;
    for (int v = 0; v < NodeSet<dim>::nodes_per_cell; ++v) {
      std::array<int, dim> p = base;
      for (int d = 0; d < dim; ++d) p[d] += (v >> d) & 1;
      cell[v] = index(p);
    }
    ns.cells.push_back(cell);
  }
  ns.finalise();
  return ns;
}

template <int dim>
NodeSet<dim> make_box(const Eigen::Matrix<double, dim, 1>& origin, const Eigen::Matrix<double, dim, 1>& size,
                      double spacing)
{
  const std::array<double, dim> wide = box_divisions<dim>(size, spacing);
  std::array<int, dim> div;
  for (int d = 0; d < dim; ++d) div[d] = static_cast<int>(wide[d]);
  return make_box_divisions<dim>(origin, size, div);
}

template struct NodeSet<2>;
template struct NodeSet<3>;
template std::array<double, 2> box_divisions<2>(const Eigen::Vector2d&, double);
template std::array<double, 3> box_divisions<3>(const Eigen::Vector3d&, double);
template NodeSet<2> make_box<2>(const Eigen::Vector2d&, const Eigen::Vector2d&, double);
template NodeSet<3> make_box<3>(const Eigen::Vector3d&, const Eigen::Vector3d&, double);
template NodeSet<2> make_box_divisions<2>(const Eigen::Vector2d&, const Eigen::Vector2d&, const std::array<int, 2>&);
template NodeSet<3> make_box_divisions<3>(const Eigen::Vector3d&, const Eigen::Vector3d&, const std::array<int, 3>&);

}  // namespace sphfem
