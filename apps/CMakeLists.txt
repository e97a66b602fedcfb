add_executable(sphfem main.cpp cmd_run.cpp cmd_describe.cpp cmd_bench.cpp cmd_compare.cpp cmd_converge.cpp cmd_diff.cpp
               fem_plugin.cpp)
target_link_libraries(sphfem PRIVATE sphfem_sph sphfem_cases sphfem_io sphfem_parallel CLI11::CLI11 fmt::fmt OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
target_link_libraries(sphfem PRIVATE sphfem_compare_lib)
# The FE reference is not linked: apps/fem_plugin.cpp dlopens sphfem_fem_plugin (fem_reference/)
# from <exe dir>/../${SPHFEM_PLUGIN_SUBDIR} for --solver fem only (issue 13 item 5).
target_compile_definitions(sphfem PRIVATE SPHFEM_PLUGIN_SUBDIR="${SPHFEM_PLUGIN_SUBDIR}")
if(SPHFEM_HAVE_DEALII)
  add_dependencies(sphfem sphfem_fem_plugin)  # building sphfem builds what --solver fem opens
  target_compile_definitions(sphfem PRIVATE SPHFEM_HAVE_DEALII)
endif()
# validate / report from an install (issue 16 item 3); install_paths.cpp is the one place that
# knows the install layout (cmake/install.cmake) and where plugins are looked for.
target_sources(sphfem PRIVATE cmd_validate.cpp cmd_score.cpp install_paths.cpp)
set_source_files_properties(install_paths.cpp PROPERTIES COMPILE_DEFINITIONS
  "SPHFEM_INSTALL_BINDIR=\"${CMAKE_INSTALL_BINDIR}\";SPHFEM_INSTALL_DATADIR=\"${CMAKE_INSTALL_DATADIR}/sphfem\";SPHFEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\";SPHFEM_CONFIGURED_PYTHON=\"${SPHFEM_PYTHON}\"")
