add_executable(sphfem main.cpp cmd_run.cpp cmd_describe.cpp cmd_bench.cpp cmd_compare.cpp cmd_converge.cpp cmd_diff.cpp)
target_link_libraries(sphfem PRIVATE sphfem_sph sphfem_cases sphfem_io CLI11::CLI11 fmt::fmt OpenMP::OpenMP_CXX)
target_link_libraries(sphfem PRIVATE sphfem_compare_lib)
if(SPHFEM_HAVE_DEALII)
  target_link_libraries(sphfem PRIVATE sphfem_fem)
  target_compile_definitions(sphfem PRIVATE SPHFEM_HAVE_DEALII)
endif()
# validate / report from an install (issue 16 item 3); install_paths.cpp is the one place that
# knows the install layout (cmake/install.cmake) and where plugins are looked for.
target_sources(sphfem PRIVATE cmd_validate.cpp cmd_score.cpp install_paths.cpp)
set_source_files_properties(install_paths.cpp PROPERTIES COMPILE_DEFINITIONS
  "SPHFEM_INSTALL_BINDIR=\"${CMAKE_INSTALL_BINDIR}\";SPHFEM_INSTALL_DATADIR=\"${CMAKE_INSTALL_DATADIR}/sphfem\";SPHFEM_INSTALL_PLUGINDIR=\"${CMAKE_INSTALL_LIBDIR}/sphfem\";SPHFEM_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\";SPHFEM_CONFIGURED_PYTHON=\"${SPHFEM_PYTHON}\"")
