# Finite-element reference with deal.II (issue 3): built only when deal.II is found (top level).
# q1_geometry.cpp is the only deal.II translation unit; the time loop (explicit_solid_{2d,3d}.cpp)
# sees plain arrays, so the library compiles in about the time of one deal.II file.
# fem_mpi.cpp (the partitioned run, issue 14) is the other deal.II translation unit.
add_library(sphfem_fem STATIC q1_geometry.cpp fem_mpi.cpp explicit_solid_2d.cpp explicit_solid_3d.cpp)
get_target_property(_sphfem_fem_options sphfem_fem COMPILE_OPTIONS)
deal_ii_setup_target(sphfem_fem)
# deal_ii_setup_target makes deal.II's own build flags (-O2 -g -pedantic ...) PUBLIC compile options:
# keep this project's flags (-O3 -march=native, no -g: fast to compile, small objects) here and on
# every target that links the library; keep deal.II's definitions and include directories.
set_target_properties(sphfem_fem PROPERTIES COMPILE_OPTIONS "${_sphfem_fem_options}" INTERFACE_COMPILE_OPTIONS "")
target_include_directories(sphfem_fem PUBLIC ${PROJECT_SOURCE_DIR})
# Tests include deal.II headers through fem_reference/dealii_mesh.h.
target_include_directories(sphfem_fem SYSTEM INTERFACE ${DEAL_II_INCLUDE_DIRS})
# deal_ii_setup_target uses the plain target_link_libraries signature, so this call must too
# (plain = transitive, as PUBLIC).
target_link_libraries(sphfem_fem sphfem_parallel sphfem_verification sphfem_cases sphfem_io sphfem_materials OpenMP::OpenMP_CXX Eigen3::Eigen fmt::fmt
                      nlohmann_json::nlohmann_json)

# The plugin `sphfem` opens for --solver fem (issue 13 item 5; fem_reference/fem_plugin_abi.h,
# apps/fem_plugin.h): the FE reference and its own copies of the project's libraries in one shared
# object, so that only a process that runs the FE solver loads deal.II. The static libraries it
# takes in are compiled position-independent; -fno-semantic-interposition keeps -fPIC's code
# (inlining within a translation unit) that of the executables' default -fPIE. Only the entry
# point is exported (--exclude-libs hides the archives' symbols, -Bsymbolic binds the rest locally).
foreach(_lib sphfem_fem sphfem_parallel sphfem_verification sphfem_cases sphfem_io)
  set_property(TARGET ${_lib} PROPERTY POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${_lib} PRIVATE -fno-semantic-interposition)
endforeach()
add_library(sphfem_fem_plugin MODULE fem_plugin.cpp)
set_target_properties(sphfem_fem_plugin PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${SPHFEM_PLUGIN_SUBDIR}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_options(sphfem_fem_plugin PRIVATE -fno-semantic-interposition)
target_link_libraries(sphfem_fem_plugin PRIVATE sphfem_fem)
target_link_options(sphfem_fem_plugin PRIVATE -Wl,--exclude-libs,ALL -Wl,-Bsymbolic -Wl,--no-undefined)
# For `cmake --install` (the install rules of the executable are the top level's): next to
# ${prefix}/bin/sphfem, where apps/fem_plugin.cpp looks.
install(TARGETS sphfem_fem_plugin LIBRARY DESTINATION ${SPHFEM_PLUGIN_SUBDIR})
