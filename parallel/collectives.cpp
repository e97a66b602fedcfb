#include "parallel/collectives.h"

#include <cstring>
#include <stdexcept>

namespace sphfem::parallel {

namespace {
template <class T>
T reduce(T local, [[maybe_unused]] int op_kind)
{
#ifdef SPHFEM_HAVE_MPI
  if (active() && size() > 1) {
    T out{};
    const MPI_Op op = op_kind == 0 ? MPI_MIN : op_kind == 1 ? MPI_MAX : MPI_SUM;
    const MPI_Datatype type = std::is_same_v<T, double> ? MPI_DOUBLE : MPI_LONG_LONG;
    MPI_Allreduce(&local, &out, 1, type, op, comm());
    return out;
  }
#endif
  return local;
}
}  // namespace

double min(double local) { return reduce(local, 0); }
double max(double local) { return reduce(local, 1); }
double sum(double local) { return reduce(local, 2); }
long long sum(long long local) { return reduce(local, 2); }

void max_in_place([[maybe_unused]] double* values, [[maybe_unused]] int count)
{
#ifdef SPHFEM_HAVE_MPI
  if (active() && size() > 1) MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_DOUBLE, MPI_MAX, comm());
#endif
}

double broadcast(double value, [[maybe_unused]] int root)
{
#ifdef SPHFEM_HAVE_MPI
  if (active() && size() > 1) MPI_Bcast(&value, 1, MPI_DOUBLE, root, comm());
#endif
  return value;
}

std::vector<unsigned char> gather_owned_bytes(const std::vector<std::int32_t>& ids, const void* values,
                                              std::size_t record_bytes, std::size_t n, [[maybe_unused]] int root)
{
  const auto* in = static_cast<const unsigned char*>(values);
  std::vector<unsigned char> out;
#ifdef SPHFEM_HAVE_MPI
  if (active() && size() > 1) {
    const int p = size(), me = rank();
    const int count = static_cast<int>(ids.size());
    const int rb = static_cast<int>(record_bytes);
    std::vector<int> counts(me == root ? p : 0), displs(me == root ? p : 0);
    MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, root, comm());
    std::vector<std::int32_t> all_ids;
    std::vector<unsigned char> all_bytes;
    std::vector<int> byte_counts, byte_displs;
    if (me == root) {
      int total = 0;
      for (int r = 0; r < p; ++r) displs[r] = total, total += counts[r];
      all_ids.resize(total);
      all_bytes.resize(std::size_t(total) * record_bytes);
      byte_counts.resize(p), byte_displs.resize(p);
      for (int r = 0; r < p; ++r) byte_counts[r] = counts[r] * rb, byte_displs[r] = displs[r] * rb;
    }
    MPI_Gatherv(ids.data(), count, MPI_INT32_T, all_ids.data(), counts.data(), displs.data(), MPI_INT32_T, root,
                comm());
    MPI_Gatherv(in, count * rb, MPI_BYTE, all_bytes.data(), byte_counts.data(), byte_displs.data(), MPI_BYTE, root,
                comm());
    if (me != root) return out;
    if (all_ids.size() != n) throw std::runtime_error("gather_owned: the ranks' owned nodes do not cover the node set");
    out.resize(n * record_bytes);
    for (std::size_t k = 0; k < all_ids.size(); ++k)
      std::memcpy(out.data() + std::size_t(all_ids[k]) * record_bytes, all_bytes.data() + k * record_bytes,
                  record_bytes);
    return out;
  }
#endif
  if (ids.size() != n) throw std::runtime_error("gather_owned: the owned nodes do not cover the node set");
  out.resize(n * record_bytes);
  for (std::size_t k = 0; k < ids.size(); ++k)
    std::memcpy(out.data() + std::size_t(ids[k]) * record_bytes, in + k * record_bytes, record_bytes);
  return out;
}

void broadcast_in_place([[maybe_unused]] double* values, [[maybe_unused]] int count, [[maybe_unused]] int root)
{
#ifdef SPHFEM_HAVE_MPI
  if (active() && size() > 1) MPI_Bcast(values, count, MPI_DOUBLE, root, comm());
#endif
}

bool all(bool local) { return min(local ? 1.0 : 0.0) > 0.5; }

}  // namespace sphfem::parallel
