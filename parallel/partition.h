// One partition of the shared node set for both solvers (issue 14 item 1: "one partition serves both
// solvers, so a node has the same owner in each").
//
// The cells of the node set (hexahedra / quadrilaterals) are partitioned by METIS on the mesh's dual
// graph (METIS_PartMeshDual, cells adjacent through a face: 4 shared vertices in 3-D, 2 in 2-D), the
// FE reference's unit of work. A node is owned by the lowest rank among the owners of the cells around
// it, the rule deal.II applies to vertex degrees of freedom on subdomain interfaces, so the FE
// reference's locally owned vertices and the TL-SPH solid's owned particles are the same sets.
//
// The partition depends only on the node set and the number of parts (METIS's seed is fixed), so every
// rank computes the same one without communication, and a rerun gets the same one.
#pragma once

#include <cstdint>
#include <vector>

#include "cases/node_set.h"

namespace sphfem::parallel {

struct Partition {
  int n_parts = 1;
  std::vector<int> cell_owner;  ///< per node-set cell
  std::vector<int> node_owner;  ///< per node: min over the owners of the cells containing it

  /// The nodes `part` owns, in increasing id order.
  std::vector<std::int32_t> owned_nodes(int part) const;
  /// The cells `part` owns, in increasing id order.
  std::vector<std::int32_t> owned_cells(int part) const;
};

/// Partitions `nodes` into n_parts (>= 1). n_parts == 1 needs no METIS; n_parts > 1 throws
/// std::runtime_error in a build without METIS, or when there are fewer cells than parts.
template <int dim>
Partition partition_node_set(const NodeSet<dim>& nodes, int n_parts);

}  // namespace sphfem::parallel
