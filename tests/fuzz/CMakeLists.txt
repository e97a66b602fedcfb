# libFuzzer harnesses of the project's own readers (tests/fuzz/README.md); configured only with
# -DSPHFEM_FUZZ=ON (Clang; cmake/Sanitizers.cmake adds ASan+UBSan and coverage to every target).
# `make fuzz` runs each on its committed seed corpus, corpus/<harness>/, for FUZZ_SECONDS.
#
# The compare readers are compiled here from their own sources rather than through
# sphfem_compare_lib: the fuzz build then compiles 3 of that library's 11 translation units (and
# none of sphfem_io). A reader that moves to another file: update this list.
add_library(sphfem_fuzz_compare_readers STATIC
  ${PROJECT_SOURCE_DIR}/compare/series.cpp ${PROJECT_SOURCE_DIR}/compare/history_table.cpp
  ${PROJECT_SOURCE_DIR}/compare/tolerances.cpp)
target_include_directories(sphfem_fuzz_compare_readers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sphfem_fuzz_compare_readers
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus fmt::fmt
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOXML)

function(sphfem_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

sphfem_fuzzer(fuzz_case_reader sphfem_cases)
sphfem_fuzzer(fuzz_tolerances sphfem_fuzz_compare_readers)
sphfem_fuzzer(fuzz_pvd_series sphfem_fuzz_compare_readers)
sphfem_fuzzer(fuzz_history_table sphfem_fuzz_compare_readers)
add_custom_target(fuzzers DEPENDS fuzz_case_reader fuzz_tolerances fuzz_pvd_series fuzz_history_table)
