#include "parallel/partition.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#ifdef SPHFEM_HAVE_METIS
#include <metis.h>
#endif

namespace sphfem::parallel {

namespace {
std::vector<std::int32_t> members(const std::vector<int>& owner, int part)
{
  std::vector<std::int32_t> out;
  for (std::size_t i = 0; i < owner.size(); ++i)
    if (owner[i] == part) out.push_back(static_cast<std::int32_t>(i));
  return out;
}
}  // namespace

std::vector<std::int32_t> Partition::owned_nodes(int part) const { return members(node_owner, part); }
std::vector<std::int32_t> Partition::owned_cells(int part) const { return members(cell_owner, part); }

template <int dim>
Partition partition_node_set(const NodeSet<dim>& nodes, int n_parts)
{
  if (n_parts < 1) throw std::invalid_argument(fmt::format("partition: {} parts; expected at least 1", n_parts));
  Partition p;
  p.n_parts = n_parts;
  const std::size_t n_cells = nodes.cells.size();
  p.cell_owner.assign(n_cells, 0);
  if (n_parts > 1) {
    if (n_cells < static_cast<std::size_t>(n_parts))
      throw std::runtime_error(fmt::format("partition: {} cells cannot be split into {} parts", n_cells, n_parts));
#ifdef SPHFEM_HAVE_METIS
    constexpr int npc = NodeSet<dim>::nodes_per_cell;
    idx_t ne = static_cast<idx_t>(n_cells), nn = static_cast<idx_t>(nodes.size());
    std::vector<idx_t> eptr(n_cells + 1), eind(n_cells * npc);
    for (std::size_t e = 0; e < n_cells; ++e) {
      eptr[e] = static_cast<idx_t>(e * npc);
      for (int k = 0; k < npc; ++k) eind[e * npc + k] = nodes.cells[e][k];
    }
    eptr[n_cells] = static_cast<idx_t>(n_cells * npc);
    idx_t ncommon = dim == 3 ? 4 : 2;  // face neighbours of hexahedra / quadrilaterals
    idx_t nparts = n_parts, objval = 0;
    idx_t options[METIS_NOPTIONS];
    METIS_SetDefaultOptions(options);
    options[METIS_OPTION_SEED] = 1;  // the same partition on every rank and every run
    options[METIS_OPTION_CONTIG] = 1;
    std::vector<idx_t> epart(n_cells), npart(nodes.size());
    const int rc = METIS_PartMeshDual(&ne, &nn, eptr.data(), eind.data(), nullptr, nullptr, &ncommon, &nparts,
                                      nullptr, options, &objval, epart.data(), npart.data());
    if (rc != METIS_OK) throw std::runtime_error(fmt::format("partition: METIS_PartMeshDual failed ({})", rc));
    for (std::size_t e = 0; e < n_cells; ++e) p.cell_owner[e] = static_cast<int>(epart[e]);
#else
    throw std::runtime_error("partition: this build has no METIS (-DSPHFEM_WITH_MPI=ON with libmetis-dev)");
#endif
  }
  // Lowest owning rank among the cells around each node (deal.II's rule for interface vertices).
  p.node_owner.assign(nodes.size(), n_parts);
  for (std::size_t e = 0; e < n_cells; ++e)
    for (const auto v : nodes.cells[e]) p.node_owner[v] = std::min(p.node_owner[v], p.cell_owner[e]);
  for (std::size_t i = 0; i < p.node_owner.size(); ++i)
    if (p.node_owner[i] == n_parts)
      throw std::runtime_error(fmt::format("partition: node {} belongs to no cell", i));
  for (int r = 0; r < n_parts; ++r)
    if (std::find(p.node_owner.begin(), p.node_owner.end(), r) == p.node_owner.end())
      throw std::runtime_error(fmt::format("partition: part {} of {} owns no node", r, n_parts));
  return p;
}

template Partition partition_node_set<2>(const NodeSet<2>&, int);
template Partition partition_node_set<3>(const NodeSet<3>&, int);

}  // namespace sphfem::parallel
