# sphfem: corrected-SPH (Bonet et al., CMAME 2004) with deal.II finite-element references.
cmake_minimum_required(VERSION 3.20)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # deal_ii_setup_target accepts exactly Release or Debug.
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Release or Debug" FORCE)
endif()

project(sphfem VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# -fno-math-errno: no code here reads errno; without it GCC keeps every unused std::log / std::sqrt
# call (for its errno side effect) and guards inlined square roots with a library-call branch.
# SPHFEM_CXX_FLAGS_RELEASE replaces them (scripts/gold_spread.sh measures the gold files' spread
# with -O2; a plain -DCMAKE_CXX_FLAGS_RELEASE would be shadowed by this line).
set(SPHFEM_CXX_FLAGS_RELEASE "-O3 -DNDEBUG -fno-math-errno" CACHE STRING "Release compiler flags")
set(CMAKE_CXX_FLAGS_RELEASE "${SPHFEM_CXX_FLAGS_RELEASE}")

# The FE reference is built when deal.II is found (a warning says when it is not); the SPH side
# (solids and fluids) builds and tests without it: -DSPHFEM_WITH_DEALII=OFF.
option(SPHFEM_WITH_DEALII "Build the deal.II finite-element reference solver (fem_reference/)" ON)
option(SPHFEM_WITH_FLUIDS "Build the weakly compressible SPH fluid solver (sph/fluid/)" ON)
option(SPHFEM_NATIVE "Compile with -march=native" ON)
option(SPHFEM_BUILD_TESTS "Build the GoogleTest suite" ON)
# MPI (issue 14): both solvers on partitioned node sets (parallel/). OFF, or no MPI found, builds
# everything serial (parallel/mpi_env.h answers for one rank).
option(SPHFEM_WITH_MPI "Build the MPI-parallel solid solvers (OpenMPI + METIS)" ON)
option(SPHFEM_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" ON)
# The worked example of docs/extending.md: a quintic Wendland C4 kernel, sph.kernel = "wendland_c4"
# (cases/CMakeLists.txt: the case key accepts it only with this option).
option(SPHFEM_EXAMPLE_EXTENSION "Build the example extension (Wendland C4 kernel, docs/extending.md)" ON)
# SPHFEM_SANITIZE=address|thread, SPHFEM_FUZZ=ON: flags for every target (cmake/Sanitizers.cmake).
include(cmake/Sanitizers.cmake)

# The linker: GNU gold (binutils, so always present with the compiler; deal.II's own configuration
# links with it too, DEAL_II_LINKER_FLAGS). The default ld.bfd spends 25-35 s on each executable that
# links deal.II and the ~100 shared libraries behind it (Trilinos, PETSc, SUNDIALS, ...), most of it
# reading their symbol tables: unit_tests links in 33.6 s with ld.bfd, 2.2 s with gold (session 9,
# docs/DEVELOPING.md "Budget"). SPHFEM_LINKER= (empty) keeps the compiler's default.
set(SPHFEM_LINKER "gold" CACHE STRING "Linker for -fuse-ld= (gold, lld, bfd; empty: the compiler's default)")
if(SPHFEM_LINKER)
  include(CheckLinkerFlag)
  check_linker_flag(CXX "-fuse-ld=${SPHFEM_LINKER}" SPHFEM_LINKER_${SPHFEM_LINKER}_WORKS)
  if(NOT SPHFEM_LINKER_${SPHFEM_LINKER}_WORKS)
    message(FATAL_ERROR "SPHFEM_LINKER=${SPHFEM_LINKER}: the compiler cannot link with -fuse-ld=${SPHFEM_LINKER} "
                        "(install binutils for gold, lld for lld, or configure with -DSPHFEM_LINKER= for the default)")
  endif()
  add_link_options(-fuse-ld=${SPHFEM_LINKER})
endif()

if(SPHFEM_NATIVE)
  add_compile_options($<$<CONFIG:Release>:-march=native>)
  # ASan on an AVX-512 host: GCC 12's AVX-512 code for Eigen's fixed-size products segfaults under
  # ASan in tests that pass natively and under AVX2 (FullPivLU<Matrix3d>, session 10); the ASan tree
  # keeps AVX2 and FMA, so it checks the same intrinsics paths on any host.
  if(SPHFEM_SANITIZE STREQUAL "address")
    add_compile_options($<$<CONFIG:Release>:-mno-avx512f>)
  endif()
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# `#pragma omp simd` in headers that translation units without OpenMP include too (the laws'
# evaluate_lanes): -fopenmp-simd honours the pragma without the OpenMP runtime.
add_compile_options(-fopenmp-simd)
# Clang reports an `omp simd` loop it does not vectorise as a warning (-Wpass-failed); the lanes are
# tuned for GCC, the release compiler, and stay correct scalar code under Clang (race / fuzz trees).
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_compile_options(-Wno-pass-failed)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML)

set(SPHFEM_HAVE_MPI OFF)
if(SPHFEM_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
  find_path(SPHFEM_METIS_INCLUDE_DIR metis.h)
  find_library(SPHFEM_METIS_LIBRARY metis)
  if(MPI_CXX_FOUND AND SPHFEM_METIS_INCLUDE_DIR AND SPHFEM_METIS_LIBRARY)
    set(SPHFEM_HAVE_MPI ON)
    message(STATUS "MPI ${MPI_CXX_VERSION} and METIS found: building the MPI-parallel solvers")
  else()
    message(WARNING "MPI or METIS not found (libopenmpi-dev, libmetis-dev): building serial only")
  endif()
endif()

# Where the FE reference plugin lives relative to the prefix, in the build tree (build/lib/sphfem)
# and the install tree (${prefix}/lib/sphfem): apps/fem_plugin.h looks in <exe dir>/../${SPHFEM_PLUGIN_SUBDIR}.
set(SPHFEM_PLUGIN_SUBDIR "lib/sphfem" CACHE STRING "FE plugin directory relative to the prefix (and to bin/..)")
set(SPHFEM_HAVE_DEALII OFF)
if(SPHFEM_WITH_DEALII)
  find_package(deal.II 9.4 QUIET HINTS ${DEAL_II_DIR} $ENV{DEAL_II_DIR})
  if(deal.II_FOUND)
    set(SPHFEM_HAVE_DEALII ON)
    message(STATUS "deal.II ${DEAL_II_PACKAGE_VERSION} found: building fem_reference/")
  else()
    message(WARNING "deal.II not found: the FE reference solver is not built (SPH side only)")
  endif()
endif()

# Python with matplotlib/numpy for the report (Debian's /usr/bin/python3 first: the first
# python3 on PATH may be a separate installation without them).
set(SPHFEM_PYTHON "" CACHE FILEPATH "Python interpreter with matplotlib and numpy")
if(NOT SPHFEM_PYTHON)
  foreach(cand /usr/bin/python3 python3)
    find_program(_py NAMES ${cand} NO_CACHE)
    if(_py)
      execute_process(COMMAND ${_py} -c "import matplotlib, numpy" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
      if(_rc EQUAL 0)
        set(SPHFEM_PYTHON ${_py} CACHE FILEPATH "Python interpreter with matplotlib and numpy" FORCE)
        break()
      endif()
    endif()
    unset(_py)
  endforeach()
endif()
if(SPHFEM_PYTHON)
  message(STATUS "Report interpreter: ${SPHFEM_PYTHON}")
else()
  message(WARNING "No python3 with matplotlib and numpy found (install python3-matplotlib python3-numpy): the report cannot be drawn")
endif()

include(GNUInstallDirs)
add_subdirectory(materials)
add_subdirectory(cases)
add_subdirectory(parallel)
add_subdirectory(io)
add_subdirectory(verification)
add_subdirectory(sph)
if(SPHFEM_HAVE_DEALII)
  add_subdirectory(fem_reference)
endif()
add_subdirectory(compare)
add_subdirectory(apps)
include(cmake/install.cmake)  # cmake --install, cpack -G DEB (issue 16)

if(SPHFEM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SPHFEM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(SPHFEM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
