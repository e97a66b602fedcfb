// deal.II set-up of the FE reference: mesh from the shared node set, DoF <-> node map, and the
// reference shape gradients and JxW of Q1 elements, computed once (the only deal.II translation
// unit of the solver; explicit instantiation for dim = 2, 3).
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/grid/tria.h>

#include <fmt/format.h>

#include "fem_reference/dealii_mesh.h"
#include "fem_reference/q1_geometry.h"

namespace sphfem::fem {

template <int dim>
void make_triangulation(const NodeSet<dim>& nodes, dealii::Triangulation<dim>& tria)
{
  constexpr unsigned nv = dealii::GeometryInfo<dim>::vertices_per_cell;
  std::vector<dealii::Point<dim>> vertices(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i)
    for (int d = 0; d < dim; ++d) vertices[i][d] = nodes.X[i][d];
  std::vector<dealii::CellData<dim>> cells(nodes.cells.size());
  for (std::size_t c = 0; c < nodes.cells.size(); ++c) {
    cells[c].vertices.resize(nv);
    for (unsigned v = 0; v < nv; ++v) cells[c].vertices[v] = static_cast<unsigned>(nodes.cells[c][v]);
    cells[c].material_id = 0;
  }
  // No GridTools::consistently_order_cells / invert_all_negative_measure_cells: the builders emit
  // lexicographic, positively oriented cells (NodeSet::finalise checks det J > 0 at the Gauss
  // points, build_q1_geometry checks JxW > 0 again with deal.II's mapping).
  tria.create_triangulation(vertices, cells, dealii::SubCellData());
  if (tria.n_vertices() != nodes.size() || tria.n_active_cells() != nodes.cells.size())
    throw std::runtime_error(fmt::format("fem: deal.II mesh has {} vertices / {} cells, node set {} / {}",
                                         tria.n_vertices(), tria.n_active_cells(), nodes.size(), nodes.cells.size()));
  for (const auto& cell : tria.active_cell_iterators()) {
    const std::size_t c = cell->active_cell_index();
    for (unsigned v = 0; v < nv; ++v)
      if (cell->vertex_index(v) != static_cast<unsigned>(nodes.cells[c][v]))
        throw std::runtime_error(fmt::format("fem: deal.II renumbered vertex {} of cell {} ({} != node {})", v, c,
                                             cell->vertex_index(v), nodes.cells[c][v]));
  }
}

template <int dim>
Q1Mesh<dim>::Q1Mesh(const NodeSet<dim>& nodes) : fe(dealii::FE_Q<dim>(1), dim)
{
  make_triangulation<dim>(nodes, triangulation);
  dof_handler.reinit(triangulation);
  dof_handler.distribute_dofs(fe);
  const std::size_t n = nodes.size();
  constexpr unsigned nv = dealii::GeometryInfo<dim>::vertices_per_cell;
  if (dof_handler.n_dofs() != n * dim)
    throw std::runtime_error(fmt::format("fem: {} DoFs for {} nodes in {}-D", dof_handler.n_dofs(), n, dim));
  node_dofs.assign(n * dim, ~0u);
  dof_node.assign(dof_handler.n_dofs(), ~0u);
  dof_component.assign(dof_handler.n_dofs(), ~0u);
  for (const auto& cell : dof_handler.active_cell_iterators())
    for (unsigned v = 0; v < nv; ++v)
      for (unsigned comp = 0; comp < dim; ++comp) {
        const auto node = cell->vertex_index(v);
        const auto dof = static_cast<std::uint32_t>(cell->vertex_dof_index(v, comp));
        node_dofs[node * dim + comp] = dof;
        dof_node[dof] = node;
        dof_component[dof] = comp;
      }
  for (std::size_t k = 0; k < node_dofs.size(); ++k)
    if (node_dofs[k] == ~0u || dof_node[node_dofs[k]] != k / dim || dof_component[node_dofs[k]] != k % dim)
      throw std::runtime_error(fmt::format("fem: the DoF <-> node map is not a bijection at node {}", k / dim));
}

template <int dim>
std::size_t Q1Geometry<dim>::bytes() const
{
  return cell_nodes.size() * 4 + grad.size() * 8 + cell_gradients.size() * 4 + JxW.size() * 8 +
         cell_volume.size() * 8 + shape_value.size() * 8 +
         node_offset.size() * 8 + node_slots.size() * 4 + node_patch_volume.size() * 8 + lumped_volume.size() * 8 +
         (node_dofs.size() + dof_node.size() + dof_component.size()) * 4;
}

namespace {

/// Cells whose reference gradients agree to rounding (translates of one another: every layer of
/// an extruded node set, every cell of a box) share one copy, the first such cell's
/// (Q1Geometry::cell_gradients): the explicit step streamed 1.5 kB of gradients a cell (3-D),
/// which then stay in cache. deal.II computes a translated cell's gradients from its own vertex
/// coordinates, so they differ from the first cell's in the last bits (no two cells of the shipped
/// node sets were bitwise equal); blocks are merged when every entry, quantised to
/// kGradientQuantum of the block's largest |entry|, is the same, i.e. within that of each other.
constexpr double kGradientQuantum = 1e-12;

template <int dim>
void share_reference_gradients(Q1Geometry<dim>& g)
{
  constexpr std::size_t block = Q1Geometry<dim>::nv * Q1Geometry<dim>::nq * dim;
  std::map<std::vector<std::int64_t>, std::int32_t> classes;
  std::vector<double> shared;
  g.cell_gradients.resize(g.n_cells);
  std::vector<std::int64_t> key(block);
  for (std::size_t c = 0; c < g.n_cells; ++c) {
    const double* G = g.grad.data() + c * block;
    double scale = 0.0;
    for (std::size_t i = 0; i < block; ++i) scale = std::max(scale, std::abs(G[i]));
    const double quantum = kGradientQuantum * scale;
    for (std::size_t i = 0; i < block; ++i) key[i] = std::llround(G[i] / quantum);
    key.push_back(std::llround(std::log2(scale) * 1e6));  // blocks of different sizes never share a key
    const auto [it, added] = classes.try_emplace(key, static_cast<std::int32_t>(classes.size()));
    key.pop_back();
    if (added) shared.insert(shared.end(), G, G + block);
    g.cell_gradients[c] = it->second;
  }
  g.grad = std::move(shared);
}

}  // namespace

template <int dim>
Q1Geometry<dim> build_q1_geometry(const NodeSet<dim>& nodes)
{
  constexpr int nv = Q1Geometry<dim>::nv, nq = Q1Geometry<dim>::nq;
  const Q1Mesh<dim> mesh(nodes);
  Q1Geometry<dim> g;
  g.n_cells = nodes.cells.size();
  g.n_nodes = nodes.size();
  g.node_dofs = mesh.node_dofs;
  g.dof_node = mesh.dof_node;
  g.dof_component = mesh.dof_component;
  g.cell_nodes.resize(g.n_cells * nv);
  g.grad.resize(g.n_cells * nq * nv * dim);
  g.JxW.resize(g.n_cells * nq);
  g.cell_volume.assign(g.n_cells, 0.0);
  g.lumped_volume.assign(g.n_nodes, 0.0);
  g.shape_value.assign(nv * nq, 0.0);

  const dealii::QGauss<dim> quadrature(2);
  dealii::FEValues<dim> fe_values(mesh.fe, quadrature,
                                  dealii::update_values | dealii::update_gradients | dealii::update_JxW_values);
  // System shape function of (component 0, vertex a): FE_Q(1) numbers its shape functions by vertex.
  std::array<unsigned, nv> shape;
  for (int a = 0; a < nv; ++a) shape[a] = mesh.fe.component_to_system_index(0, a);
  std::vector<dealii::types::global_dof_index> dofs(mesh.fe.n_dofs_per_cell());
  for (const auto& cell : mesh.dof_handler.active_cell_iterators()) {
    fe_values.reinit(cell);
    cell->get_dof_indices(dofs);
    const std::size_t c = cell->active_cell_index();
    for (int a = 0; a < nv; ++a) {
      g.cell_nodes[c * nv + a] = static_cast<std::int32_t>(cell->vertex_index(a));
      if (dofs[shape[a]] != cell->vertex_dof_index(a, 0))
        throw std::runtime_error(fmt::format("fem: shape function {} of cell {} is not vertex {}", shape[a], c, a));
    }
    for (int q = 0; q < nq; ++q) {
      const double jxw = fe_values.JxW(q);
      if (!(jxw > 0.0))
        throw std::runtime_error(fmt::format("fem: cell {} has JxW = {:.3e} <= 0 at Gauss point {} (inverted or "
                                             "wrongly ordered vertices)", c, jxw, q));
      g.JxW[c * nq + q] = jxw;
      g.cell_volume[c] += jxw;
      for (int a = 0; a < nv; ++a) {
        const dealii::Tensor<1, dim> grad = fe_values.shape_grad_component(shape[a], q, 0);
        for (int k = 0; k < dim; ++k) g.grad[((c * dim + k) * nv + a) * nq + q] = grad[k];
        const double N = fe_values.shape_value_component(shape[a], q, 0);
        g.lumped_volume[g.cell_nodes[c * nv + a]] += N * jxw;
        if (c == 0) g.shape_value[a * nq + q] = N;
        // Reference-cell functions: the same values on every cell (a changed mapping would break it).
        else if (!(std::abs(N - g.shape_value[a * nq + q]) <= 1e-14))
          throw std::runtime_error(fmt::format("fem: cell {}: shape value N_{}(xi_{}) = {:.17g} differs from cell 0's",
                                               c, a, q, N));
      }
    }
  }

  share_reference_gradients(g);

  // Node incidence in increasing slot order (fixed summation order).
  g.node_offset.assign(g.n_nodes + 1, 0);
  for (std::int32_t node : g.cell_nodes) ++g.node_offset[node + 1];
  for (std::size_t i = 0; i < g.n_nodes; ++i) g.node_offset[i + 1] += g.node_offset[i];
  g.node_slots.resize(g.cell_nodes.size());
  std::vector<std::int64_t> fill(g.node_offset.begin(), g.node_offset.end() - 1);
  for (std::size_t s = 0; s < g.cell_nodes.size(); ++s)
    g.node_slots[fill[g.cell_nodes[s]]++] = static_cast<std::int32_t>(s);
  g.node_patch_volume.assign(g.n_nodes, 0.0);
  for (std::size_t i = 0; i < g.n_nodes; ++i)
    for (std::int64_t k = g.node_offset[i]; k < g.node_offset[i + 1]; ++k)
      g.node_patch_volume[i] += g.cell_volume[g.node_slots[k] / nv];

  // Row-sum lumping: deal.II's int N_i dV must be the node set's volume (both exact with 2-point
  // Gauss for trilinear maps; 1e-12 relative leaves room for a few roundings only).
  for (std::size_t i = 0; i < g.n_nodes; ++i)
    if (!(std::abs(g.lumped_volume[i] - nodes.volume[i]) <= 1e-12 * nodes.volume[i]))
      throw std::runtime_error(fmt::format("fem: node {}: deal.II row-sum volume {:.15e} != node set volume {:.15e}",
                                           i, g.lumped_volume[i], nodes.volume[i]));
  return g;
}

std::string dealii_version() { return DEAL_II_PACKAGE_VERSION; }

template struct Q1Mesh<2>;
template struct Q1Mesh<3>;
template struct Q1Geometry<2>;
template struct Q1Geometry<3>;
template void make_triangulation<2>(const NodeSet<2>&, dealii::Triangulation<2>&);
template void make_triangulation<3>(const NodeSet<3>&, dealii::Triangulation<3>&);
template Q1Geometry<2> build_q1_geometry<2>(const NodeSet<2>&);
template Q1Geometry<3> build_q1_geometry<3>(const NodeSet<3>&);

}  // namespace sphfem::fem
