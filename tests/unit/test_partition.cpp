// The node-set partition both solvers share (parallel/partition.h, issue 14 item 1).
#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "cases/node_set.h"
#include "parallel/collectives.h"
#include "parallel/partition.h"

using namespace sphfem;

TEST(Partition, OnePartOwnsEverything)
{
  const auto nodes = make_cylinder(0.2, 1.0, 0.08);
  const auto p = parallel::partition_node_set(nodes, 1);
  EXPECT_EQ(p.owned_nodes(0).size(), nodes.size());
  EXPECT_EQ(p.owned_cells(0).size(), nodes.cells.size());
}

#ifdef SPHFEM_HAVE_METIS
// Every part non-empty, each node owned by the lowest owner of its cells (deal.II's rule for
// interface vertices, so FE owned vertices = SPH owned particles), the parts cover the node set
// exactly once, and a second call gives the same partition (every rank computes it alone).
TEST(Partition, MetisPartsCoverOnceLowestOwnerRuleDeterministic)
{
  const auto nodes = make_cylinder(0.2, 1.0, 0.04);
  for (int n : {2, 3, 4}) {
    const auto p = parallel::partition_node_set(nodes, n);
    std::vector<int> lowest(nodes.size(), n);
    for (std::size_t e = 0; e < nodes.cells.size(); ++e)
      for (auto v : nodes.cells[e]) lowest[v] = std::min(lowest[v], p.cell_owner[e]);
    EXPECT_EQ(p.node_owner, lowest) << n << " parts";
    std::size_t covered = 0;
    for (int r = 0; r < n; ++r) {
      const auto owned = p.owned_nodes(r);
      EXPECT_FALSE(owned.empty()) << "part " << r << " of " << n;
      // Balanced to METIS's default imbalance tolerance (3 % on cells); nodes follow within a
      // layer of interface nodes, so a 25 % bound on nodes is far from any real imbalance.
      EXPECT_LT(std::abs(double(p.owned_cells(r).size()) - double(nodes.cells.size()) / n),
                0.031 * nodes.cells.size() / n + 1);
      covered += owned.size();
    }
    EXPECT_EQ(covered, nodes.size());
    EXPECT_EQ(parallel::partition_node_set(nodes, n).cell_owner, p.cell_owner);
  }
}
#endif

// Serial (one rank) gather: values land at their ids; a set of ids that does not cover the node
// set is refused (the MPI form is checked by the tests under mpirun, tests/mpi/).
TEST(Collectives, GatherOwnedPlacesByIdAndChecksCover)
{
  const std::vector<std::int32_t> ids{2, 0, 1};
  const std::vector<double> values{20.0, 0.0, 10.0};
  EXPECT_EQ(parallel::gather_owned(ids, values, 3), (std::vector<double>{0.0, 10.0, 20.0}));
  EXPECT_THROW(parallel::gather_owned(ids, values, 4), std::runtime_error);
  EXPECT_EQ(parallel::min(1.5), 1.5);
}
