// The FE reference on MPI (issue 14 items 1, 4): what one rank of a partitioned run owns, computes
// and receives. explicit_solid.h ("MPI") has the method; this header is plain data (no deal.II), so
// the time loop (explicit_solid_impl.h) stays a deal.II-free translation unit; fem_mpi.cpp builds it
// with deal.II's parallel::shared::Triangulation, DoFHandler and a LinearAlgebra::distributed::Vector.
//
// Owner computes, with one layer of redundant ghost work, so that no floating-point sum changes
// order with the rank count:
//   owned nodes   node_owner == rank (parallel/partition.h: the lowest owner of the node's cells,
//                 the rule deal.II's DoFHandler applies to vertex DoFs on subdomain interfaces;
//                 checked against the DoFHandler's locally owned DoFs at set-up);
//   cells         every cell holding an owned node: the rank's own cells and the ghost cells
//                 around its owned interface nodes. Their forces are computed on this rank (the
//                 ghost ones redundantly, by the same kernel on the same inputs as on their owner),
//                 so an owned node's force is the serial sum over all its cells in the serial order;
//                 their J2 history is advanced here too (identical to the owner's, step by step);
//   ghost nodes   the vertices of those cells owned elsewhere: their positions arrive once per step
//                 (update_ghosts), the only per-step communication besides three reductions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cases/case_reader.h"
#include "cases/node_set.h"
#include "cases/run_control.h"
#include "parallel/collectives.h"
#include "parallel/partition.h"

namespace sphfem::fem {

template <int dim>
struct FemDistribution {
  int rank = 0, size = 1;
  std::vector<std::int32_t> owned_nodes;  ///< node ids, increasing
  std::vector<std::int32_t> cells;        ///< cells holding an owned node, increasing
  /// Per entry of `cells`: this rank counts the cell's energy, dissipation, wave rate and
  /// inversion check, i.e. it is the lowest owner of the cell's vertices (every cell is computed
  /// there; its partition owner may own none of its vertices and not compute it at all).
  std::vector<char> cell_owned;
  std::vector<std::int32_t> ghost_nodes;  ///< vertices of `cells` owned by other ranks, increasing
  /// The entries of `cells` whose Gauss-point history this rank contributes to a checkpoint: those
  /// whose lowest vertex owner is this rank (every cell is in the `cells` of exactly that rank, its
  /// history advanced there; the cell's own owner need not hold one of its vertices).
  std::vector<std::int32_t> kept_cells;
  std::size_t n_owned_cells = 0;

  /// Positions of the ghost nodes from their owners: x[node * dim + d] of the owned nodes in, of the
  /// ghost nodes out (LinearAlgebra::distributed::Vector::update_ghost_values; values are copied,
  /// never summed, so they are bitwise the owner's).
  void update_ghosts(double* x) const;
  /// Bytes this rank receives per update_ghosts (ghost DoFs x 8).
  std::size_t ghost_bytes() const { return ghost_nodes.size() * dim * sizeof(double); }

  struct Exchange;  ///< the deal.II partitioner and vector (fem_mpi.cpp)
  std::shared_ptr<Exchange> exchange;
};

/// This rank's share of `partition` (computed by every rank alike): the deal.II shared triangulation
/// with subdomain ids partition.cell_owner, its DoFHandler, the checks above and the ghost exchange.
/// Throws std::runtime_error when deal.II's ownership or numbering departs from the partition's.
template <int dim>
FemDistribution<dim> make_fem_distribution(const NodeSet<dim>& nodes, const parallel::Partition& partition);

}  // namespace sphfem::fem

namespace sphfem::fem {

/// MPI_Bcast of n doubles from rank 0 (identity on one rank).
void broadcast_from_root(double* values, int n);
/// Element-wise maximum of n doubles over the ranks, in place (exact; identity on one rank): the
/// FE step's one reduction (stable-step rate and failed element together).
void max_in_place(double* values, int n);

/// The full nodal array on rank 0 from each rank's owned entries of `local` (indexed by node id;
/// only the owned entries are read): parallel::gather_owned, moving fixed-size Eigen values as
/// bytes. Other ranks get an empty vector.
template <int dim, class T>
std::vector<T> gather_nodal(const FemDistribution<dim>& D, const std::vector<T>& local)
{
  struct Bytes {
    unsigned char b[sizeof(T)];
  };
  std::vector<Bytes> mine(D.owned_nodes.size());
  for (std::size_t k = 0; k < mine.size(); ++k) std::memcpy(mine[k].b, &local[D.owned_nodes[k]], sizeof(T));
  const std::vector<Bytes> all = parallel::gather_owned(D.owned_nodes, mine, local.size());
  std::vector<T> out(all.size());
  for (std::size_t i = 0; i < all.size(); ++i) std::memcpy(static_cast<void*>(&out[i]), all[i].b, sizeof(T));
  return out;
}

}  // namespace sphfem::fem

namespace sphfem::fem {

/// The run options of a rank of a partitioned run: only rank 0 prints. Checkpoints and restarts
/// work as on one rank (rank 0 writes the gathered state, every rank reads it: explicit_solid_
/// checkpoint.h); the stop signal is agreed across ranks by ExplicitSolid::run.
inline RunOptions distributed_options(const RunOptions& o)
{
  RunOptions r = o;
  r.quiet = o.quiet || parallel::rank() != 0;
  return r;
}

}  // namespace sphfem::fem
