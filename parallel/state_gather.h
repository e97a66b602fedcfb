// The whole solver state on rank 0 for a checkpoint under MPI (issue 14 item 3, issue 15 item 4).
//
// Both partitioned solvers keep every per-node (per-cell) array at full length on every rank and
// keep current only the entries they own. A checkpoint is written by rank 0 alone, in the serial
// format: these collectives first overwrite rank 0's entries of the other ranks' rows with their
// owners' values (the other ranks' arrays are left as they are), and gather the per-rank shares of
// the accumulators (this rank's plastic dissipation, ...) into rank order, so that a restart on the
// same rank count hands every rank its own share back and the rank-summed figures continue bitwise.
// On one rank each is a copy of the rank's own values.
#pragma once

#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "parallel/collectives.h"

namespace sphfem::parallel {

/// Collective: `field` holds n = field.size() / per_id records of `per_id` consecutive T per id; on
/// `root` the records of every id arrive from the rank that passes it in `ids` (ids disjoint across
/// ranks, covering 0..n-1 together). Other ranks' fields are unchanged.
template <class T>
void gather_records_to_root(const std::vector<std::int32_t>& ids, std::vector<T>& field, std::size_t per_id = 1,
                            int root = 0)
{
  // T is plain data moved as bytes (doubles, fixed-size Eigen matrices of doubles, the J2 history
  // struct: Eigen's matrices are not formally trivially copyable, so no static_assert here).
  const std::size_t record = per_id * sizeof(T), n = field.size() / per_id;
  std::vector<unsigned char> mine(ids.size() * record);
  const auto* src = reinterpret_cast<const unsigned char*>(field.data());
  for (std::size_t i = 0; i < ids.size(); ++i) std::memcpy(mine.data() + i * record, src + std::size_t(ids[i]) * record, record);
  const std::vector<unsigned char> all = gather_owned_bytes(ids, mine.data(), record, n, root);
  if (!all.empty()) std::memcpy(static_cast<void*>(field.data()), all.data(), all.size());
}

/// Collective: every rank's `local` on `root`, in rank order (other ranks get an empty vector).
template <class T>
std::vector<T> gather_shares(T local, int root = 0)
{
  static_assert(std::is_trivially_copyable_v<T>, "shares move as bytes");
  const std::vector<std::int32_t> me{static_cast<std::int32_t>(rank())};
  const std::vector<unsigned char> all = gather_owned_bytes(me, &local, sizeof(T), static_cast<std::size_t>(size()), root);
  std::vector<T> out(all.size() / sizeof(T));
  if (!out.empty()) std::memcpy(static_cast<void*>(out.data()), all.data(), all.size());
  return out;
}

}  // namespace sphfem::parallel
