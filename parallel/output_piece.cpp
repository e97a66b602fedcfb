#include "parallel/output_piece.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

namespace sphfem::parallel {

OutputPiece::OutputPiece(std::size_t n_nodes, int nodes_per_cell, const std::vector<std::int32_t>& cells,
                         const Partition& part, int me)
    : rank_(me), size_(part.n_parts)
{
  const std::size_t nv = static_cast<std::size_t>(nodes_per_cell);
  const std::size_t nc = cells.size() / nv;
  if (part.cell_owner.size() != nc || part.node_owner.size() != n_nodes)
    throw std::invalid_argument(fmt::format("OutputPiece: a partition of {} cells / {} nodes for {} cells / {} nodes",
                                            part.cell_owner.size(), part.node_owner.size(), nc, n_nodes));
  // The Halo's rows (header): nodes 0..n-1 with empty rows, then one row per cell, its vertices.
  std::vector<int> owner(part.node_owner);
  owner.insert(owner.end(), part.cell_owner.begin(), part.cell_owner.end());
  std::vector<std::int64_t> offset(n_nodes + 1, 0);
  offset.reserve(n_nodes + nc + 1);
  for (std::size_t c = 0; c < nc; ++c) offset.push_back(offset.back() + static_cast<std::int64_t>(nv));
  halo_ = std::make_unique<Halo>(offset, cells, owner, me);

  std::vector<char> in_piece(n_nodes, 0);
  for (std::size_t c = 0; c < nc; ++c) {
    if (part.cell_owner[c] != me) continue;
    cell_ids_.push_back(static_cast<std::int64_t>(c));
    for (std::size_t v = 0; v < nv; ++v) in_piece[cells[c * nv + v]] = 1;
  }
  std::vector<std::int32_t> local(n_nodes, -1);
  for (std::size_t a = 0; a < n_nodes; ++a)
    if (in_piece[a]) local[a] = static_cast<std::int32_t>(nodes_.size()), nodes_.push_back(static_cast<std::int32_t>(a));
  connectivity_.reserve(cell_ids_.size() * nv);
  for (std::int64_t c : cell_ids_)
    for (std::size_t v = 0; v < nv; ++v) connectivity_.push_back(local[cells[static_cast<std::size_t>(c) * nv + v]]);
}

}  // namespace sphfem::parallel
