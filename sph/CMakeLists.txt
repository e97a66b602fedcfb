# Corrected SPH: kernels, neighbour search, reference gradients, total-Lagrangian solid.
# Never includes deal.II.
add_library(sphfem_sph STATIC neighbour_search.cpp corrected_gradient.cpp total_lagrangian.cpp total_lagrangian_checkpoint.cpp updated_lagrangian.cpp)
if(SPHFEM_WITH_FLUIDS)
  target_sources(sphfem_sph PRIVATE fluid/neighbour_list.cpp fluid/fluid_setup.cpp fluid/fluid_solver.cpp
                 fluid/fluid_run.cpp fluid/fluid_output.cpp fluid/fluid_analysis.cpp fluid/fluid_checkpoint.cpp)
  target_compile_definitions(sphfem_sph PUBLIC SPHFEM_HAVE_FLUIDS)
  # The fluid pair loops are vectorised with `omp simd`; sqrt vectorises only without errno.
  set_source_files_properties(fluid/fluid_solver.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
endif()
target_include_directories(sphfem_sph PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sphfem_sph PUBLIC sphfem_verification sphfem_cases sphfem_io sphfem_materials OpenMP::OpenMP_CXX Eigen3::Eigen fmt::fmt
                      nlohmann_json::nlohmann_json)
