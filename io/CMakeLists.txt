# Output schema shared by both solvers (docs/outputs.md): VTU/PVD series, history.csv,
# summary.json, all written atomically (temporary file + rename).

# Build identity (io/build_info.h): regenerated at every build by cmake/write_build_info.cmake.
string(TOUPPER "${CMAKE_BUILD_TYPE}" _sphfem_bt)
set(_sphfem_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_sphfem_bt}}")
if(SPHFEM_NATIVE AND _sphfem_bt STREQUAL "RELEASE")
  string(APPEND _sphfem_flags " -march=native")
endif()
set(SPHFEM_BUILD_INFO_HEADER ${CMAKE_BINARY_DIR}/generated/sphfem_build_info.h)
add_custom_target(sphfem_build_info
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${SPHFEM_BUILD_INFO_HEADER}
          "-DCOMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}" -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
          "-DFLAGS=${_sphfem_flags}" -P ${PROJECT_SOURCE_DIR}/cmake/write_build_info.cmake
  BYPRODUCTS ${SPHFEM_BUILD_INFO_HEADER}
  COMMENT "sphfem build identity (git describe, compiler, flags)")

add_library(sphfem_io STATIC vtu_series.cpp atomic_file.cpp history.cpp solid_recorder.cpp run_info.cpp build_info.cpp checkpoint.cpp run_checkpoint.cpp)
add_dependencies(sphfem_io sphfem_build_info)
target_include_directories(sphfem_io PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(sphfem_io PUBLIC sphfem_cases sphfem_parallel fmt::fmt nlohmann_json::nlohmann_json PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
