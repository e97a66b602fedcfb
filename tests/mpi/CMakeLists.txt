# MPI tests (issue 14 item 4): sphfem under mpirun, registered only when the build has MPI
# (SPHFEM_HAVE_MPI). Each test starts mpirun itself (OMPI_ALLOW_RUN_AS_ROOT, --oversubscribe,
# --bind-to none, OMP_NUM_THREADS=1: tests/mpi/mpi_run.h) and is RUN_SERIAL, so ctest -j2 does not
# stack several ranks' worth of processes on the two cores.
# mpi_frames_equal (series_equal.h): a partitioned run's frames against the serial run's through the
# compare reader, for fem_compare_ranks.py.
add_executable(mpi_frames_equal mpi_frames_equal.cpp)
target_include_directories(mpi_frames_equal PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(mpi_frames_equal PRIVATE sphfem_compare_lib fmt::fmt)
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
if(NOT SPHFEM_HAVE_DEALII)
  list(FILTER sources EXCLUDE REGEX "/test_fem[^/]*\\.cpp$")
endif()
if(NOT sources)
  return()
endif()
add_executable(mpi_tests ${sources})
target_include_directories(mpi_tests PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mpi_tests PRIVATE sphfem_cases sphfem_io sphfem_compare_lib GTest::gtest_main nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(mpi_tests PRIVATE SPHFEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SPHFEM_BINARY="$<TARGET_FILE:sphfem>"
                                             SPHFEM_MPIEXEC="${MPIEXEC_EXECUTABLE}")
add_dependencies(mpi_tests sphfem mpi_frames_equal)
gtest_discover_tests(mpi_tests PROPERTIES LABELS mpi RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60
                     WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
