# compare/: reads both solvers' outputs (VTU/PVD through VTK, history.csv, summary.json), matches
# nodes by node_id, and computes centrelines, field differences, case metrics, tolerance checks
# and convergence tables (issue 5; docs/outputs.md describes what it writes).
add_library(sphfem_compare_lib STATIC
  series.cpp history_table.cpp node_matching.cpp centreline.cpp field_difference.cpp
  mesh_interpolator.cpp case_metrics.cpp tolerances.cpp compare_runs.cpp convergence.cpp gold_diff.cpp
  time_to_solution.cpp
  score.cpp)
target_include_directories(sphfem_compare_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sphfem_compare_lib
  PUBLIC sphfem_io Eigen3::Eigen nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus fmt::fmt
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
# find_tolerances() falls back to cases/<name>/tolerances.toml of this source tree.
target_compile_definitions(sphfem_compare_lib PRIVATE SPHFEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
