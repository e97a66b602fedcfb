// Reference-configuration factors of Q1 elements on the shared node set, computed ONCE with
// deal.II (Triangulation + FESystem<dim>(FE_Q<dim>(1), dim) + FEValues with QGauss<dim>(2)) and
// stored as plain arrays, so that the explicit time loop never reinitialises FEValues, never
// re-assembles a mass matrix and never includes a deal.II header (q1_geometry.cpp is the only
// translation unit of the solver that does).
//
// Layout (c cell, q Gauss point, a cell vertex in deal.II lexicographic order, k direction):
//   grad[((s * dim + k) * nv + a) * nq + q] = dN_a/dX_k (X_q)     reference shape gradients of
//                                            s = cell_gradients[c] (translated cells share one block)
//   JxW[c * nq + q]                          = w_q det(dX/dxi)(X_q)
// Gauss points run fastest, so the element kernel works on all 2^dim points of a cell at once
// (one SIMD vector of 8 doubles in 3-D, 4 in 2-D).
// Node incidence (CSR) lists, for every node, the slots c * nv + a of the cells that hold it, in
// increasing order, so that nodal sums (internal force, projections) are gathers in a fixed order:
// no atomics, and results independent of the number of threads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cases/node_set.h"

namespace sphfem::fem {

template <int dim>
struct Q1Geometry {
  static constexpr int nv = 1 << dim;  ///< vertices per cell
  static constexpr int nq = 1 << dim;  ///< Gauss points per cell (2 per direction)

  std::size_t n_cells = 0, n_nodes = 0;
  std::vector<std::int32_t> cell_nodes;  ///< c * nv + a -> node id (== deal.II vertex index)
  std::vector<double> grad;              ///< reference shape gradients, layout above (one block per class)
  std::vector<std::int32_t> cell_gradients; ///< c -> its block of grad (translated cells share one)
  std::vector<double> JxW;               ///< quadrature weight x Jacobian determinant [m^dim]
  std::vector<double> cell_volume;       ///< V_e = sum_q JxW [m^dim]
  std::vector<std::int64_t> node_offset; ///< CSR offsets into node_slots, n_nodes + 1
  std::vector<std::int32_t> node_slots;  ///< c * nv + a, grouped by node
  std::vector<double> node_patch_volume; ///< sum of V_e over the cells sharing the node [m^dim]
  /// Q1 shape values N_a(xi_q) at the Gauss points of the reference cell, [a * nq + q]: the same on
  /// every cell (functions of the reference coordinates), so the reference Gauss-point positions
  /// are X_q = sum_a N_a(xi_q) X_a (quadrature_point()); the step never uses them.
  std::vector<double> shape_value;
  /// Row sums of the consistent volume matrix from deal.II, sum_e sum_q N_a(X_q) JxW_q, in node
  /// order; equals NodeSet::volume (checked at set-up).
  std::vector<double> lumped_volume;
  /// deal.II DoF of (node, component): node_dofs[node * dim + component]; and the inverse maps.
  std::vector<std::uint32_t> node_dofs, dof_node, dof_component;

  std::size_t bytes() const;
  /// dN_a/dX_k at Gauss point q of cell c.
  double gradient(std::size_t c, int q, int a, int k) const
  {
    return grad[((static_cast<std::size_t>(cell_gradients[c]) * dim + k) * nv + a) * nq + q];
  }
  /// The dim * nv * nq gradients of cell c, [k][a][q].
  const double* cell_gradient_block(std::size_t c) const
  {
    return grad.data() + static_cast<std::size_t>(cell_gradients[c]) * dim * nv * nq;
  }
  /// Reference position X_q of Gauss point q of cell c on the node set the geometry was built on.
  Eigen::Matrix<double, dim, 1> quadrature_point(const NodeSet<dim>& nodes, std::size_t c, int q) const
  {
    Eigen::Matrix<double, dim, 1> X = Eigen::Matrix<double, dim, 1>::Zero();
    for (int a = 0; a < nv; ++a) X += shape_value[a * nq + q] * nodes.X[cell_nodes[c * nv + a]];
    return X;
  }
};

/// Builds the deal.II mesh on `nodes` (vertex i == node i, cell c == NodeSet cell c; orientation
/// checked: every JxW > 0) and precomputes the factors above. Throws std::runtime_error naming the
/// cell when a check fails.
template <int dim>
Q1Geometry<dim> build_q1_geometry(const NodeSet<dim>& nodes);

/// "9.4.1": the deal.II the reference was built with (run provenance).
std::string dealii_version();

}  // namespace sphfem::fem
