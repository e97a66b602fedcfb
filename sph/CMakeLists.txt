# Corrected SPH: kernels, neighbour search, reference gradients, total-Lagrangian solid.
# Never includes deal.II.
add_library(sphfem_sph STATIC neighbour_search.cpp corrected_gradient.cpp total_lagrangian.cpp total_lagrangian_checkpoint.cpp updated_lagrangian.cpp)
# The TL-SPH step inlines its per-particle passes and the laws into one parallel region per step, for
# 2 laws x 2 dimensions x 2 neighbour-index forms: past GCC's default unit growth (20 %) the inliner
# then outlined small helpers of the hot loops (Eigen assignments, the gather's pair update), 1.7x
# slower; with the default large-function-growth the J2 step outlined its Eigen assignments (J2
# 10 % slower). The larger budgets apply to this file only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(total_lagrangian.cpp PROPERTIES COMPILE_OPTIONS "--param=inline-unit-growth=1000;--param=large-function-growth=1000")
endif()
if(SPHFEM_WITH_FLUIDS)
  target_sources(sphfem_sph PRIVATE fluid/neighbour_list.cpp fluid/fluid_setup.cpp fluid/fluid_solver.cpp
                 fluid/fluid_run.cpp fluid/fluid_output.cpp fluid/fluid_analysis.cpp fluid/fluid_checkpoint.cpp)
  target_compile_definitions(sphfem_sph PUBLIC SPHFEM_HAVE_FLUIDS)
  # The fluid pair loops are vectorised with `omp simd`; sqrt vectorises only without errno, and
  # GCC 12 if-converts their selects (kernel cut-off, minimum image) only without trapping math:
  # with it the loops stayed scalar (docs/method.md, fluid performance).
  set_source_files_properties(fluid/fluid_solver.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
endif()
target_include_directories(sphfem_sph PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sphfem_sph PUBLIC sphfem_verification sphfem_cases sphfem_io sphfem_parallel sphfem_materials OpenMP::OpenMP_CXX Eigen3::Eigen fmt::fmt
                      nlohmann_json::nlohmann_json)
