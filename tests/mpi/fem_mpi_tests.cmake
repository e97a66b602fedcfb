# The FE reference on 2, 3, 4 MPI ranks against its 1-rank run (issue 14 item 4): the cylinder at
# its gold settings (tests/gold/oscillating_cylinder/commands), whole run, and the Taylor bar at R/2.5
# (its gold spacing) for its first 20 us (impact, plastic front, wall contact; the whole 80 us run
# costs four times as much on each of 4 rank counts, beyond the test budget). Included by
# tests/CMakeLists.txt only with MPI and deal.II. RUN_SERIAL: a test's ranks fill the machine.
# mpi.fem_<case>_ranks1 is the 1-rank reference run (a fixture the others require).
find_program(SPHFEM_MPIEXEC NAMES mpirun mpiexec)
find_program(SPHFEM_PYTHON3 NAMES python3)
if(SPHFEM_MPIEXEC AND SPHFEM_PYTHON3)
  set(_cases
      "cylinder|${PROJECT_SOURCE_DIR}/cases/oscillating_cylinder/case.toml|discretisation.spacing=0.16"
      "taylor_bar_first20us|${PROJECT_SOURCE_DIR}/cases/taylor_bar/case.toml|discretisation.spacing=0.00128@time.end=20e-6")
  foreach(_c IN LISTS _cases)
    string(REPLACE "|" ";" _f "${_c}")
    list(GET _f 0 _name)
    list(GET _f 1 _case)
    list(GET _f 2 _sets)
    foreach(_n 1 2 3 4)
      add_test(NAME mpi.fem_${_name}_ranks${_n}
               COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:sphfem> -DMPIEXEC=${SPHFEM_MPIEXEC}
                       -DPYTHON=${SPHFEM_PYTHON3} -DCOMPARE=${CMAKE_CURRENT_LIST_DIR}/fem_compare_ranks.py
                       -DCASE=${_case} -DSETS=${_sets} -DRANKS=${_n} -DFRAMES_EQUAL=$<TARGET_FILE:mpi_frames_equal>
                       -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/mpi_fem_${_name}
                       -P ${CMAKE_CURRENT_LIST_DIR}/fem_mpi_run.cmake)
      set_tests_properties(mpi.fem_${_name}_ranks${_n} PROPERTIES LABELS mpi RUN_SERIAL TRUE)
      if(_n EQUAL 1)  # the reference run, once per case
        set_tests_properties(mpi.fem_${_name}_ranks1 PROPERTIES FIXTURES_SETUP mpi_fem_${_name})
      else()
        set_tests_properties(mpi.fem_${_name}_ranks${_n} PROPERTIES FIXTURES_REQUIRED mpi_fem_${_name})
      endif()
    endforeach()
  endforeach()
endif()
