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
/// Element-wise max of `count` values across ranks, in place (one reduction for several maxima: the
/// TL-SPH step reduces its wave modulus, unstable particle and stop signal together).
void max_in_place(double* values, int count);
/// The value of rank `root` on every rank.
double broadcast(double value, int root);
/// The `count` values of rank `root` on every rank, in place.
void broadcast_in_place(double* values, int count, int root);
/// True when every rank passes true (a barrier).
bool all(bool local);

/// The byte-level gather behind gather_owned: `values` holds ids.size() records of `record_bytes`
/// each; `root` gets n records in id order (other ranks an empty vector).
std::vector<unsigned char> gather_owned_bytes(const std::vector<std::int32_t>& ids, const void* values,
                                              std::size_t record_bytes, std::size_t n, int root = 0);

/// Every rank passes the ids of the nodes it owns (any order, disjoint across ranks, covering 0..n-1
/// together) and their values; `root` receives all n values in id order, other ranks an empty vector.
template <class T>
std::vector<T> gather_owned(const std::vector<std::int32_t>& ids, const std::vector<T>& values, std::size_t n,
                            int root = 0)
{
  static_assert(std::is_trivially_copyable_v<T>, "gather_owned moves values as bytes");
  if (ids.size() != values.size()) throw std::invalid_argument("gather_owned: ids and values differ in length");
  const std::vector<unsigned char> bytes = gather_owned_bytes(ids, values.data(), sizeof(T), n, root);
  std::vector<T> out(bytes.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

}  // namespace sphfem::parallel
