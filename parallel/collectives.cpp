#include "parallel/collectives.h"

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

}  // namespace sphfem::parallel
