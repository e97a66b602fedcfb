// deal.II side of the FE reference on MPI (fem_mpi.h): the node set as a parallel::shared::
// Triangulation partitioned by parallel/partition.h, the vector DoFHandler that defines which rank
// owns which vertex, and the ghost exchange of positions through LinearAlgebra::distributed::Vector.
// A serial build (no MPI) still compiles this file: make_fem_distribution is then never called.
#include "fem_reference/fem_mpi.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#include "fem_reference/dealii_mesh.h"

#ifdef SPHFEM_HAVE_MPI
#include <deal.II/base/index_set.h>
#include <deal.II/base/partitioner.h>
#include <deal.II/distributed/shared_tria.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/lac/la_parallel_vector.h>

#include "parallel/mpi_env.h"
#endif

namespace sphfem::fem {

#ifdef SPHFEM_HAVE_MPI
template <int dim>
struct FemDistribution<dim>::Exchange {
  std::shared_ptr<const dealii::Utilities::MPI::Partitioner> partitioner;
  mutable dealii::LinearAlgebra::distributed::Vector<double> vec;
  std::vector<unsigned> owned_local, ghost_local;  ///< [k * dim + d] -> local index in vec
};

template <int dim>
void FemDistribution<dim>::update_ghosts(double* x) const
{
  Exchange& e = *exchange;
  e.vec.zero_out_ghost_values();
  for (std::size_t k = 0; k < owned_nodes.size(); ++k)
    for (int d = 0; d < dim; ++d)
      e.vec.local_element(e.owned_local[k * dim + d]) = x[std::size_t(owned_nodes[k]) * dim + d];
  e.vec.update_ghost_values();
  for (std::size_t k = 0; k < ghost_nodes.size(); ++k)
    for (int d = 0; d < dim; ++d) x[std::size_t(ghost_nodes[k]) * dim + d] = e.vec.local_element(e.ghost_local[k * dim + d]);
}

template <int dim>
FemDistribution<dim> make_fem_distribution(const NodeSet<dim>& nodes, const parallel::Partition& p)
{
  constexpr unsigned nv = dealii::GeometryInfo<dim>::vertices_per_cell;
  FemDistribution<dim> out;
  const MPI_Comm comm = parallel::comm();
  out.rank = parallel::rank();
  out.size = parallel::size();
  if (p.n_parts != out.size)
    throw std::runtime_error(fmt::format("fem: a partition into {} parts for {} ranks", p.n_parts, out.size));

  // The whole node set on every rank (shared triangulation), cells owned by partition.cell_owner,
  // with artificial cells beyond the ghost layer (so the ghost exchange is point to point).
  using SharedTria = dealii::parallel::shared::Triangulation<dim>;
  SharedTria tria(comm, dealii::Triangulation<dim>::none, true, SharedTria::partition_custom_signal);
  const auto assign = [&] {
    for (const auto& cell : tria.active_cell_iterators())
      cell->set_subdomain_id(static_cast<dealii::types::subdomain_id>(p.cell_owner[cell->active_cell_index()]));
  };
  tria.signals.create.connect(assign);
  tria.signals.post_refinement.connect(assign);
  make_triangulation<dim>(nodes, tria);  // vertex i == node i, cell c == node-set cell c (checked)
  for (const auto& cell : tria.active_cell_iterators()) {
    const std::size_t c = cell->active_cell_index();
    if (cell->is_locally_owned() != (p.cell_owner[c] == out.rank))
      throw std::runtime_error(fmt::format("fem: rank {}: deal.II's owner of cell {} is not the partition's ({})",
                                           out.rank, c, p.cell_owner[c]));
  }
  const dealii::FESystem<dim> fe(dealii::FE_Q<dim>(1), dim);
  dealii::DoFHandler<dim> dof_handler(tria);
  dof_handler.distribute_dofs(fe);
  const dealii::IndexSet& owned_dofs = dof_handler.locally_owned_dofs();

  // node -> DoF of its first component (a vertex's dim DoFs are consecutive in the global
  // numbering of FESystem on vertices: checked below) on every non-artificial cell.
  constexpr auto none = dealii::numbers::invalid_dof_index;
  std::vector<dealii::types::global_dof_index> node_dof(nodes.size() * dim, none);
  for (const auto& cell : dof_handler.active_cell_iterators()) {
    if (cell->is_artificial()) continue;
    for (unsigned v = 0; v < nv; ++v)
      for (unsigned d = 0; d < dim; ++d) node_dof[cell->vertex_index(v) * dim + d] = cell->vertex_dof_index(v, d);
  }

  out.owned_nodes = p.owned_nodes(out.rank);
  std::vector<char> is_owned(nodes.size(), 0);
  for (const auto i : out.owned_nodes) is_owned[i] = 1;
  for (const auto i : out.owned_nodes)
    for (int d = 0; d < dim; ++d)
      if (node_dof[i * dim + d] == none || !owned_dofs.is_element(node_dof[i * dim + d]))
        throw std::runtime_error(fmt::format("fem: rank {}: node {} is the partition's but not deal.II's", out.rank, i));
  if (owned_dofs.n_elements() != out.owned_nodes.size() * dim)
    throw std::runtime_error(fmt::format("fem: rank {} owns {} DoFs in deal.II, {} nodes in the partition", out.rank,
                                         owned_dofs.n_elements(), out.owned_nodes.size()));

  // The cells holding an owned node, and their vertices owned elsewhere.
  std::vector<char> is_ghost(nodes.size(), 0);
  for (std::size_t c = 0; c < nodes.cells.size(); ++c) {
    bool touches = false;
    for (const auto a : nodes.cells[c]) touches = touches || is_owned[a];
    if (!touches) continue;
    out.cells.push_back(static_cast<std::int32_t>(c));
    int lowest = out.size;
    for (const auto a : nodes.cells[c]) {
      if (!is_owned[a]) is_ghost[a] = 1;
      lowest = std::min(lowest, p.node_owner[a]);
    }
    // The cell's sums and maxima are counted by the lowest owner of its vertices, which always
    // computes it (it owns a vertex), not by the cell's partition owner: METIS may give a cell to
    // a rank that owns none of its vertices (each one's owner is the lowest owner of its cells),
    // and that rank never computes the cell.
    out.cell_owned.push_back(lowest == out.rank ? 1 : 0);
    out.n_owned_cells += lowest == out.rank ? 1 : 0;
    if (lowest == out.rank) out.kept_cells.push_back(static_cast<std::int32_t>(c));
  }
  for (std::size_t i = 0; i < nodes.size(); ++i)
    if (is_ghost[i]) out.ghost_nodes.push_back(static_cast<std::int32_t>(i));
  std::vector<dealii::types::global_dof_index> ghost_dofs;
  for (const auto i : out.ghost_nodes)
    for (int d = 0; d < dim; ++d) {
      if (node_dof[i * dim + d] == none)
        throw std::runtime_error(fmt::format("fem: rank {}: ghost node {} lies on an artificial cell", out.rank, i));
      ghost_dofs.push_back(node_dof[i * dim + d]);
    }
  std::sort(ghost_dofs.begin(), ghost_dofs.end());
  dealii::IndexSet ghosts(dof_handler.n_dofs());
  ghosts.add_indices(ghost_dofs.begin(), ghost_dofs.end());
  ghosts.compress();

  auto e = std::make_shared<typename FemDistribution<dim>::Exchange>();
  e->partitioner = std::make_shared<const dealii::Utilities::MPI::Partitioner>(owned_dofs, ghosts, comm);
  e->vec.reinit(e->partitioner);
  e->owned_local.resize(out.owned_nodes.size() * dim);
  e->ghost_local.resize(out.ghost_nodes.size() * dim);
  for (std::size_t k = 0; k < out.owned_nodes.size(); ++k)
    for (int d = 0; d < dim; ++d)
      e->owned_local[k * dim + d] = e->partitioner->global_to_local(node_dof[out.owned_nodes[k] * dim + d]);
  for (std::size_t k = 0; k < out.ghost_nodes.size(); ++k)
    for (int d = 0; d < dim; ++d)
      e->ghost_local[k * dim + d] = e->partitioner->global_to_local(node_dof[out.ghost_nodes[k] * dim + d]);
  out.exchange = std::move(e);
  return out;
}
void broadcast_from_root(double* values, int n)
{
  if (parallel::active() && parallel::size() > 1) MPI_Bcast(values, n, MPI_DOUBLE, 0, parallel::comm());
}
void max_in_place(double* values, int n)
{
  if (parallel::active() && parallel::size() > 1)
    MPI_Allreduce(MPI_IN_PLACE, values, n, MPI_DOUBLE, MPI_MAX, parallel::comm());
}
#else
void broadcast_from_root(double*, int) {}
void max_in_place(double*, int) {}

template <int dim>
struct FemDistribution<dim>::Exchange {};

template <int dim>
void FemDistribution<dim>::update_ghosts(double*) const
{
}

template <int dim>
FemDistribution<dim> make_fem_distribution(const NodeSet<dim>&, const parallel::Partition&)
{
  throw std::runtime_error("fem: this build has no MPI (-DSPHFEM_WITH_MPI=ON with OpenMPI and METIS)");
}
#endif

template struct FemDistribution<2>;
template struct FemDistribution<3>;
template FemDistribution<2> make_fem_distribution<2>(const NodeSet<2>&, const parallel::Partition&);
template FemDistribution<3> make_fem_distribution<3>(const NodeSet<3>&, const parallel::Partition&);

}  // namespace sphfem::fem
