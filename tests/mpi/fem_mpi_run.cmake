# One FE identity check under mpirun (issue 14 item 4), run by ctest (fem_mpi_tests.cmake):
#   cmake -DEXE=sphfem -DMPIEXEC=mpirun -DPYTHON=python3 -DCOMPARE=fem_compare_ranks.py -DCASE=case.toml
#         "-DSETS=key=value@key=value..." -DRANKS=2 -DWORKDIR=dir -DFRAMES_EQUAL=mpi_frames_equal
#         -P fem_mpi_run.cmake
# runs the case with --solver fem on RANKS ranks into WORKDIR/ranksN; RANKS=1 is the reference (the
# fixture of the others), RANKS > 1 is compared with it by fem_compare_ranks.py (bitwise; energies
# within their derived bound).
set(_sets)
string(REPLACE "@" ";" SETS "${SETS}")  # "@": a ctest argument cannot carry a list separator
foreach(_s IN LISTS SETS)
  list(APPEND _sets --set ${_s})
endforeach()
set(ENV{OMPI_ALLOW_RUN_AS_ROOT} 1)
set(ENV{OMPI_ALLOW_RUN_AS_ROOT_CONFIRM} 1)
set(ENV{OMP_NUM_THREADS} 1)
# On a shared 2-core host the ranks must yield while they wait (busy polling of several ranks per
# core stalls every collective for a scheduler time slice).
set(ENV{OMPI_MCA_mpi_yield_when_idle} 1)
set(_mpi ${MPIEXEC} --oversubscribe --bind-to none)
function(_run n dir)
  file(REMOVE_RECURSE ${dir})
  execute_process(COMMAND ${_mpi} -np ${n} ${EXE} run ${CASE} --solver fem --quiet --out ${dir} ${_sets}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "mpirun -np ${n}: exit ${rc}\n${out}\n${err}")
  endif()
endfunction()
file(MAKE_DIRECTORY ${WORKDIR})
_run(${RANKS} ${WORKDIR}/ranks${RANKS})
if(RANKS EQUAL 1)
  return()
endif()
execute_process(COMMAND ${PYTHON} ${COMPARE} ${WORKDIR}/ranks1 ${WORKDIR}/ranks${RANKS} ${FRAMES_EQUAL} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the ${RANKS}-rank FE run departs from the 1-rank run (above)")
endif()
