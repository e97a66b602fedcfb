# GoogleTest suites, one executable per ctest label: unit, verification, regression, heavy.
# `make test` runs all but heavy. Sources are picked up per folder; files named fem_*.cpp need
# deal.II and are built only when it is found.
include(GoogleTest)

function(sphfem_test_suite label)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${label}/*.cpp)
  set(fem_sources ${sources})
  list(FILTER fem_sources INCLUDE REGEX "/fem_[^/]*\\.cpp$")
  list(FILTER sources EXCLUDE REGEX "/fem_[^/]*\\.cpp$")
  if(SPHFEM_HAVE_DEALII)
    list(APPEND sources ${fem_sources})
  endif()
  if(NOT SPHFEM_WITH_FLUIDS)
    list(FILTER sources EXCLUDE REGEX "/test_fluid[^/]*\\.cpp$")
  endif()
  if(NOT sources)
    return()
  endif()
  set(target ${label}_tests)
  add_executable(${target} ${sources})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE sphfem_sph sphfem_cases sphfem_io sphfem_parallel sphfem_materials GTest::gtest_main
                        OpenMP::OpenMP_CXX)
  if(TARGET sphfem_compare_lib)
    target_link_libraries(${target} PRIVATE sphfem_compare_lib)
  endif()
  if(SPHFEM_HAVE_DEALII)
    target_link_libraries(${target} PRIVATE sphfem_fem)
    target_compile_definitions(${target} PRIVATE SPHFEM_HAVE_DEALII)
  endif()
  target_compile_definitions(${target} PRIVATE SPHFEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               SPHFEM_BINARY="$<TARGET_FILE:sphfem>")
  add_dependencies(${target} sphfem)
  gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

sphfem_test_suite(unit)
sphfem_test_suite(verification)
sphfem_test_suite(regression)
sphfem_test_suite(heavy)
if(SPHFEM_HAVE_MPI)
  add_subdirectory(mpi)  # sphfem under mpirun (issue 14)
endif()

# Command-line checks: exit code and message of the sphfem executable.
# sphfem_cli_test(NAME EXIT_CODE REGEX ARGS...)
function(sphfem_cli_test name code regex)
  add_test(NAME cli.${name}
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:sphfem> -DCODE=${code} -DREGEX=${regex}
                   "-DARGS=${ARGN}" -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/cli_${name}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect.cmake)
  set_tests_properties(cli.${name} PROPERTIES LABELS unit)
endfunction()
include(${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_tests.cmake)

# The FE reference under mpirun (issue 14): only with MPI and the deal.II plugin.
if(SPHFEM_HAVE_MPI AND TARGET sphfem_fem_plugin)
  include(${CMAKE_CURRENT_SOURCE_DIR}/mpi/fem_mpi_tests.cmake)
endif()
