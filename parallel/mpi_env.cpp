#include "parallel/mpi_env.h"

#include <cstdlib>
#include <stdexcept>

#include <fmt/format.h>

namespace sphfem::parallel {

namespace {
bool g_active = false;
bool g_adopted = false;  // MPI initialised by another copy of this library (the FE plugin's host)
int g_rank = 0;
int g_size = 1;
}  // namespace

bool launched_under_mpi()
{
  // Open MPI, MPICH/Hydra (PMI), PMIx-based launchers, and Slurm's srun with PMI.
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS", "PMI_RANK"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

Session::Session(int& argc, char**& argv)
{
#ifdef SPHFEM_HAVE_MPI
  if (!launched_under_mpi()) return;
  // The FE plugin carries its own copy of this library (fem_reference/CMakeLists.txt): its Session
  // adopts the MPI that the executable's Session initialised, and leaves finalising to it.
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) {
    g_active = g_adopted = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_size);
    return;
  }
  int provided = 0;
  if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
    throw std::runtime_error("MPI_Init_thread failed");
  if (provided < MPI_THREAD_FUNNELED)
    throw std::runtime_error(fmt::format("the MPI library gives thread level {} below MPI_THREAD_FUNNELED", provided));
  g_active = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
#else
  (void)argc;
  (void)argv;
#endif
}

Session::~Session()
{
#ifdef SPHFEM_HAVE_MPI
  if (g_active && !g_adopted) {
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (!finalised) MPI_Finalize();
  }
#endif
}

bool active() { return g_active; }
int rank() { return g_rank; }
int size() { return g_size; }
std::string describe() { return fmt::format("{} rank{}", g_size, g_size == 1 ? "" : "s"); }

#ifdef SPHFEM_HAVE_MPI
MPI_Comm comm() { return g_active ? MPI_COMM_WORLD : MPI_COMM_SELF; }
#endif

}  // namespace sphfem::parallel
