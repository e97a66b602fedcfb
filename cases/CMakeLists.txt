# Case-file schema and validation, and the node-set builders both solvers consume.
add_library(sphfem_cases STATIC case_reader.cpp scene.cpp node_set.cpp memory_estimate.cpp)
target_include_directories(sphfem_cases PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sphfem_cases PUBLIC sphfem_materials Eigen3::Eigen tomlplusplus::tomlplusplus fmt::fmt)
# docs/extending.md's example extension: sph.kernel = "wendland_c4" (sph/kernels.h) for solids.
if(SPHFEM_EXAMPLE_EXTENSION)
  set_source_files_properties(scene.cpp PROPERTIES COMPILE_DEFINITIONS SPHFEM_EXAMPLE_EXTENSION)
endif()
