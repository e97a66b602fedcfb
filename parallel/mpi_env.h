// The MPI session of a sphfem process (issue 14), and the one place that knows whether MPI exists.
//
// MPI is initialised only when the process was launched by an MPI starter (mpirun / mpiexec / srun set
// their rank variables in the environment), so a plain `sphfem run` starts in milliseconds and never
// touches the MPI runtime (issue 13 item 5). Initialisation asks for MPI_THREAD_FUNNELED: OpenMP threads
// inside each rank, MPI called only from the master thread (issue 14 item 2).
//
// Without SPHFEM_HAVE_MPI (a build with -DSPHFEM_WITH_MPI=OFF, or no MPI found) every function here
// answers for one rank, so serial code needs no #ifdef: rank() == 0, size() == 1, active() == false.
#pragma once

#include <string>

#ifdef SPHFEM_HAVE_MPI
#include <mpi.h>
#endif

namespace sphfem::parallel {

/// Whether the environment says this process was started by an MPI launcher (OMPI_COMM_WORLD_SIZE,
/// PMI_SIZE, PMIX_RANK, MPI_LOCALNRANKS or SLURM's PMI variables).
bool launched_under_mpi();

/// RAII: initialises MPI (MPI_THREAD_FUNNELED) when launched_under_mpi() and MPI is built in, and
/// finalises it at the end of its scope. One per process, constructed first thing in main().
class Session {
 public:
  Session(int& argc, char**& argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

/// Whether MPI was initialised by the Session (a run under mpirun, even with -np 1).
bool active();
/// This process's rank in MPI_COMM_WORLD (0 when not active).
int rank();
/// The number of ranks (1 when not active).
int size();
/// "1 rank" / "4 ranks" (run summaries).
std::string describe();

#ifdef SPHFEM_HAVE_MPI
/// MPI_COMM_WORLD when active(), MPI_COMM_SELF otherwise (so collective helpers work in both cases).
MPI_Comm comm();
#endif

}  // namespace sphfem::parallel
