# MPI session and the node-set partition shared by both solvers (issue 14). Without MPI
# (-DSPHFEM_WITH_MPI=OFF or none found) the library still builds and answers for one rank.
add_library(sphfem_parallel STATIC mpi_env.cpp partition.cpp collectives.cpp halo.cpp output_piece.cpp)
target_include_directories(sphfem_parallel PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sphfem_parallel PUBLIC sphfem_cases fmt::fmt)
if(SPHFEM_HAVE_MPI)
  target_compile_definitions(sphfem_parallel PUBLIC SPHFEM_HAVE_MPI SPHFEM_HAVE_METIS)
  target_link_libraries(sphfem_parallel PUBLIC MPI::MPI_CXX PRIVATE ${SPHFEM_METIS_LIBRARY})
  target_include_directories(sphfem_parallel PRIVATE ${SPHFEM_METIS_INCLUDE_DIR})
endif()
