// One rank's piece of a partitioned run's VTU frames (issue 14 item 3, docs/outputs.md "MPI").
//
// Under mpirun every rank writes its own piece of each frame and rank 0 a .pvtu naming the pieces
// (io/vtu_series.h), so no rank holds or writes the whole nodal state of a frame. A piece is the
// rank's owned node-set cells (Partition::cell_owner == rank), in increasing cell id, with every
// vertex of those cells: the pieces together hold every cell exactly once, and a node on a partition
// interface appears in every piece whose cells touch it (the reader, compare/series.h, counts it once
// by node_id). Every owned node is in the piece (its owner is the lowest owner of its cells).
//
// The vertices of owned cells that another rank owns are brought from their owners by a
// parallel::Halo built over the cells' vertex lists instead of the SPH neighbour rows (rows n + c,
// c a cell, owner cell_owner[c], row = its vertices; the node rows are empty): values are copied,
// never recomputed, so a node's copies in several pieces are bitwise its owner's value.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "cases/node_set.h"
#include "parallel/halo.h"
#include "parallel/partition.h"

namespace sphfem::parallel {

class OutputPiece {
 public:
  /// `cells`: the node-set cells' vertices, flat (`nodes_per_cell` per cell, node ids); `n_nodes`
  /// the node count; `part` the run's partition; `me` this rank.
  OutputPiece(std::size_t n_nodes, int nodes_per_cell, const std::vector<std::int32_t>& cells,
              const Partition& part, int me);

  int rank() const { return rank_; }
  int size() const { return size_; }
  /// The piece's vertices: node ids, increasing.
  const std::vector<std::int32_t>& nodes() const { return nodes_; }
  /// The piece's cells: node-set cell ids, increasing.
  const std::vector<std::int64_t>& cell_ids() const { return cell_ids_; }
  /// The piece's cells' vertices, flat, as indices into nodes().
  const std::vector<std::int32_t>& connectivity() const { return connectivity_; }
  /// Vertices of the piece owned by other ranks (received by fill()).
  std::size_t received_nodes() const { return halo_->received_nodes(); }

  /// Collective: writes the owners' values of the piece's non-owned vertices into `field` (one T
  /// per node id, plain data, the owned entries current on every rank).
  template <class T>
  void fill(T* field) const
  {
    halo_->start(field);
    halo_->finish();
  }

 private:
  int rank_ = 0, size_ = 1;
  std::vector<std::int32_t> nodes_, connectivity_;
  std::vector<std::int64_t> cell_ids_;
  std::unique_ptr<Halo> halo_;  ///< its exchange buffers change in fill(): behind a const interface
};

/// This rank's piece of `nodes`' frames under `part` (the node set's cells, lexicographic vertex
/// order, as the serial frames write them).
template <int dim>
std::shared_ptr<OutputPiece> make_output_piece(const NodeSet<dim>& nodes, const Partition& part, int me)
{
  std::vector<std::int32_t> cells;
  cells.reserve(nodes.cells.size() * NodeSet<dim>::nodes_per_cell);
  for (const auto& c : nodes.cells) cells.insert(cells.end(), c.begin(), c.end());
  return std::make_shared<OutputPiece>(nodes.size(), NodeSet<dim>::nodes_per_cell, cells, part, me);
}

}  // namespace sphfem::parallel
