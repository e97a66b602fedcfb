// FE reference set-up (issue 3): the deal.II mesh is the shared node set (vertex i == node i, cell
// order kept, positive orientation), the DoF <-> node map is a bijection, and the row-sum lumped
// mass rho0 NodeSet::volume equals deal.II's row sums of the consistent mass matrix.
#include <gtest/gtest.h>

#include <cmath>

#include <deal.II/base/function.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/numerics/matrix_tools.h>

#include "common/test_scenes.h"
#include "fem_reference/dealii_mesh.h"
#include "fem_reference/q1_geometry.h"

using namespace sphfem;

namespace {

template <int dim>
NodeSet<dim> jittered_box(double spacing, double jitter)
{
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(dim, spacing),
                                                    {"initial.position_jitter=" + std::to_string(jitter)});
  return build_node_set<dim>(scene);
}

template <int dim>
void check_mesh(const NodeSet<dim>& nodes)
{
  const fem::Q1Mesh<dim> mesh(nodes);
  ASSERT_EQ(mesh.triangulation.n_vertices(), nodes.size());
  ASSERT_EQ(mesh.triangulation.n_active_cells(), nodes.cells.size());
  const auto& vertices = mesh.triangulation.get_vertices();
  for (std::size_t i = 0; i < nodes.size(); ++i)
    for (int d = 0; d < dim; ++d) ASSERT_EQ(vertices[i][d], nodes.X[i][d]) << "vertex " << i;  // copied, exact
  for (const auto& cell : mesh.triangulation.active_cell_iterators()) {
    const std::size_t c = cell->active_cell_index();
    for (unsigned v = 0; v < (1u << dim); ++v) ASSERT_EQ(cell->vertex_index(v), unsigned(nodes.cells[c][v]));
    // Orientation: deal.II's own measure of every cell is positive (no inverted cell to fix).
    EXPECT_GT(cell->measure(), 0.0) << "cell " << c;
  }
  // DoF <-> node: a bijection, component by component.
  ASSERT_EQ(mesh.dof_handler.n_dofs(), dim * nodes.size());
  std::vector<char> seen(mesh.dof_handler.n_dofs(), 0);
  for (std::size_t i = 0; i < nodes.size(); ++i)
    for (int d = 0; d < dim; ++d) {
      const auto dof = mesh.node_dofs[i * dim + d];
      ASSERT_LT(dof, seen.size());
      EXPECT_EQ(seen[dof]++, 0);
      EXPECT_EQ(mesh.dof_node[dof], i);
      EXPECT_EQ(mesh.dof_component[dof], unsigned(d));
    }
}

/// rho0 V_i against deal.II: row sums of the consistent mass M_ij = int rho0 phi_i . phi_j, assembled
/// by MatrixCreator::create_mass_matrix with QGauss(3) (exact for N_i N_j det J on trilinear cells).
template <int dim>
void check_lumped_mass(const NodeSet<dim>& nodes)
{
  const double rho0 = 1100.0;
  const fem::Q1Mesh<dim> mesh(nodes);
  dealii::DynamicSparsityPattern dsp(mesh.dof_handler.n_dofs());
  dealii::DoFTools::make_sparsity_pattern(mesh.dof_handler, dsp);
  dealii::SparsityPattern sparsity;
  sparsity.copy_from(dsp);
  dealii::SparseMatrix<double> M(sparsity);
  const dealii::Functions::ConstantFunction<dim> density(rho0);
  dealii::MatrixCreator::create_mass_matrix(mesh.dof_handler, dealii::QGauss<dim>(3), M, &density);

  double total = 0.0;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const double lumped = rho0 * nodes.volume[i];
    for (int d = 0; d < dim; ++d) {
      const auto row = mesh.node_dofs[i * dim + d];
      double row_sum = 0.0;
      for (auto it = M.begin(row); it != M.end(row); ++it) row_sum += it->value();
      // 1e-12: both are exact integrals of polynomials, differing only by the rounding of ~27 terms.
      EXPECT_NEAR(row_sum, lumped, 1e-12 * lumped) << "node " << i << " component " << d;
    }
    total += lumped;
  }
  // sum_i rho0 V_i = rho0 |mesh|, |mesh| from deal.II's cell measures; 1e-12: rounding of the sums.
  const double volume = dealii::GridTools::volume(mesh.triangulation);
  EXPECT_NEAR(total, rho0 * volume, 1e-12 * rho0 * volume);
  EXPECT_NEAR(nodes.total_volume(), volume, 1e-12 * volume);

  // The solver's own set-up check: deal.II's int N_i dV is NodeSet::volume.
  const fem::Q1Geometry<dim> g = fem::build_q1_geometry<dim>(nodes);
  for (std::size_t i = 0; i < nodes.size(); ++i) EXPECT_NEAR(g.lumped_volume[i], nodes.volume[i], 1e-12 * nodes.volume[i]);
}

}  // namespace

TEST(FemMesh, BoxVerticesCellsAndDofs2D) { check_mesh<2>(jittered_box<2>(0.05, 0.2)); }
TEST(FemMesh, BoxVerticesCellsAndDofs3D) { check_mesh<3>(jittered_box<3>(0.1, 0.2)); }
TEST(FemMesh, CylinderVerticesCellsAndDofs) { check_mesh<3>(make_cylinder(0.32, 3.24, 0.16)); }

TEST(FemMesh, LumpedMassIsConsistentRowSum2D) { check_lumped_mass<2>(jittered_box<2>(0.05, 0.25)); }
TEST(FemMesh, LumpedMassIsConsistentRowSum3D) { check_lumped_mass<3>(jittered_box<3>(0.1, 0.25)); }
TEST(FemMesh, LumpedMassIsConsistentRowSumCylinder) { check_lumped_mass<3>(make_cylinder(0.32, 3.24, 0.16)); }

TEST(FemMesh, GeometryFactorsAreDealIIs)
{
  // Spot check of the stored layout against an independent evaluation: for an axis-aligned box
  // cell, dN_a/dX_k at Gauss point xi_q = (1 +- 1/sqrt3)/2 is s_k(a)/h_k prod_{d != k} n_d(xi_q).
  const NodeSet<3> nodes = make_box_divisions<3>(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.2, 0.3, 0.5), {1, 1, 1});
  const fem::Q1Geometry<3> g = fem::build_q1_geometry<3>(nodes);
  const double h[3] = {0.2, 0.3, 0.5};
  const double xi[2] = {0.5 - 0.5 / std::sqrt(3.0), 0.5 + 0.5 / std::sqrt(3.0)};
  for (int q = 0; q < 8; ++q) {
    EXPECT_NEAR(g.JxW[q], 0.2 * 0.3 * 0.5 / 8, 1e-15);  // w_q det J = V / 8
    for (int a = 0; a < 8; ++a)
      for (int k = 0; k < 3; ++k) {
        double expected = (((a >> k) & 1) ? 1.0 : -1.0) / h[k];
        for (int d = 0; d < 3; ++d)
          if (d != k) {
            const double t = xi[(q >> d) & 1];
            expected *= ((a >> d) & 1) ? t : 1.0 - t;
          }
        EXPECT_NEAR(g.gradient(0, q, a, k), expected, 1e-13) << "q " << q << " a " << a << " k " << k;
      }
  }
}

namespace {

/// max over cells, Gauss points of |sum_a X_a (x) grad N_a(X_q) - I| with the cell's own vertices
/// and the gradients the geometry gives the cell (shared or not): 0 to rounding for the right ones.
template <int dim>
double reference_identity_error(const NodeSet<dim>& nodes, const fem::Q1Geometry<dim>& g)
{
  constexpr int nv = fem::Q1Geometry<dim>::nv, nq = fem::Q1Geometry<dim>::nq;
  double worst = 0.0;
  for (std::size_t c = 0; c < g.n_cells; ++c)
    for (int q = 0; q < nq; ++q) {
      Eigen::Matrix<double, dim, dim> F = -Eigen::Matrix<double, dim, dim>::Identity();
      for (int a = 0; a < nv; ++a)
        for (int i = 0; i < dim; ++i)
          for (int k = 0; k < dim; ++k) F(i, k) += nodes.X[g.cell_nodes[c * nv + a]][i] * g.gradient(c, q, a, k);
      worst = std::max(worst, F.cwiseAbs().maxCoeff());
    }
  return worst;
}

}  // namespace

TEST(FemMesh, TranslatedCellsShareOneCopyOfTheirReferenceGradients)
{
  // The cylinder's layers are translates along its axis (and the central square's cells of one
  // another): one gradient block per class, not per cell, and each cell's (shared) gradients must
  // still reproduce its own reference map, sum_a X_a (x) grad N_a = I at every Gauss point, to
  // rounding (1e-12: a cell given another class's block is off by O(1), a sharing quantum of
  // 1e-12 of the block's largest entry times the vertex coordinates ~ 1e-12).
  const NodeSet<3> cyl = make_cylinder(0.32, 3.24, 0.04);  // 81 layers of 192 cells
  const fem::Q1Geometry<3> g = fem::build_q1_geometry<3>(cyl);
  const std::size_t classes = g.grad.size() / (3 * 8 * 8);
  EXPECT_LE(classes, 2 * 192u);  // measured 201 (a few section cells split at a quantum boundary)
  EXPECT_GE(classes, 16u);       // the ring's cells differ from one another
  EXPECT_LT(reference_identity_error(cyl, g), 1e-12);
  // A jittered box has no two cells alike: every cell keeps its own block.
  const NodeSet<3> box = jittered_box<3>(0.1, 0.2);
  const fem::Q1Geometry<3> gb = fem::build_q1_geometry<3>(box);
  EXPECT_EQ(gb.grad.size(), gb.n_cells * 3 * 8 * 8);
  EXPECT_LT(reference_identity_error(box, gb), 1e-12);
}

TEST(FemMesh, InvertedCellIsRejected)
{
  NodeSet<3> nodes = make_box_divisions<3>(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1), {2, 1, 1});
  std::swap(nodes.cells[1][0], nodes.cells[1][1]);  // mirror cell 1 in x: negative Jacobian
  std::swap(nodes.cells[1][2], nodes.cells[1][3]);
  std::swap(nodes.cells[1][4], nodes.cells[1][5]);
  std::swap(nodes.cells[1][6], nodes.cells[1][7]);
  EXPECT_ANY_THROW(fem::build_q1_geometry<3>(nodes));
}
