// The few collectives both solvers need (issue 14), written once: min / max / sum across ranks and the
// gather of owned per-node values into node-id order on one rank (outputs, compare).
//
// Min and max are exact in any order, so a stable step or a final length reduced across ranks equals
// the serial one bitwise; a floating-point sum is not (its order changes with the partition), which is
// why solvers keep per-node work in node order and reduce only diagnostics with sum().
// In a serial build, or when MPI is not active, each is the identity.
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "parallel/mpi_env.h"

namespace sphfem::parallel {

double min(double local);
double max(double local);
double sum(double local);
long long sum(long long local);

/// Every rank passes the ids of the nodes it owns (any order, disjoint across ranks, covering 0..n-1
/// together) and their values; `root` receives all n values in id order, other ranks an empty vector.
template <class T>
std::vector<T> gather_owned(const std::vector<std::int32_t>& ids, const std::vector<T>& values, std::size_t n,
                            int root = 0)
{
  static_assert(std::is_trivially_copyable_v<T>, "gather_owned moves values as bytes");
  if (ids.size() != values.size()) throw std::invalid_argument("gather_owned: ids and values differ in length");
  std::vector<T> out;
#ifdef SPHFEM_HAVE_MPI
  if (active() && size() > 1) {
    const int p = size(), me = rank();
    const int count = static_cast<int>(ids.size());
    std::vector<int> counts(me == root ? p : 0), displs(me == root ? p : 0);
    MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, root, comm());
    std::vector<std::int32_t> all_ids;
    std::vector<unsigned char> all_bytes;
    std::vector<int> byte_counts, byte_displs;
    if (me == root) {
      int total = 0;
      for (int r = 0; r < p; ++r) displs[r] = total, total += counts[r];
      all_ids.resize(total);
      all_bytes.resize(std::size_t(total) * sizeof(T));
      byte_counts.resize(p), byte_displs.resize(p);
      for (int r = 0; r < p; ++r)
        byte_counts[r] = counts[r] * int(sizeof(T)), byte_displs[r] = displs[r] * int(sizeof(T));
    }
    MPI_Gatherv(ids.data(), count, MPI_INT32_T, all_ids.data(), counts.data(), displs.data(), MPI_INT32_T, root,
                comm());
    MPI_Gatherv(values.data(), count * int(sizeof(T)), MPI_BYTE, all_bytes.data(), byte_counts.data(),
                byte_displs.data(), MPI_BYTE, root, comm());
    if (me != root) return out;
    if (all_ids.size() != n) throw std::runtime_error("gather_owned: the ranks' owned nodes do not cover the node set");
    out.resize(n);
    for (std::size_t k = 0; k < all_ids.size(); ++k)
      std::memcpy(&out[all_ids[k]], all_bytes.data() + k * sizeof(T), sizeof(T));
    return out;
  }
#endif
  (void)root;
  if (ids.size() != n) throw std::runtime_error("gather_owned: the owned nodes do not cover the node set");
  out.resize(n);
  for (std::size_t k = 0; k < ids.size(); ++k) out[ids[k]] = values[k];
  return out;
}

}  // namespace sphfem::parallel
