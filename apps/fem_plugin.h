// The FE reference as a plugin opened at run time (issue 13 item 5; the boundary is described in
// fem_reference/fem_plugin_abi.h). `sphfem` never links deal.II: an SPH run, `describe`, `compare`
// and the rest start without it, and only a run with --solver fem dlopens the plugin.
//
// Where the plugin is looked for (the one place that knows; fem_plugin_search_path):
//   1. $SPHFEM_PLUGIN_DIR/libsphfem_fem_plugin.so when SPHFEM_PLUGIN_DIR is set (and only there);
//   2. <directory of the sphfem executable>/../SPHFEM_PLUGIN_SUBDIR/libsphfem_fem_plugin.so, with
//      SPHFEM_PLUGIN_SUBDIR the CMake cache variable (default lib/sphfem): the build tree puts the
//      plugin in build/lib/sphfem/ beside build/bin/sphfem, and `cmake --install` puts it in
//      ${prefix}/lib/sphfem/ beside ${prefix}/bin/sphfem (fem_reference/CMakeLists.txt), so one
//      relative rule serves both trees.
// MPI, once the project has it, gets the same treatment (docs/DEVELOPING.md, "Loaded on demand").
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sphfem {
struct Scene;
struct RunOptions;
}  // namespace sphfem

namespace sphfem::app {

/// The candidate plugin files, in the order they are tried.
std::vector<std::string> fem_plugin_search_path();

/// The first candidate that exists, or "" when none does.
std::string find_fem_plugin();

/// Throws CaseError (exit 2) naming where it looked when the plugin is missing, without opening it
/// (commands that start `sphfem run --solver fem` children check this first).
void require_fem_plugin();

/// Runs the FE reference on `scene` through the plugin and returns its summary entry. Throws
/// CaseError when the plugin is missing or from another build (exit 2) or the case is bad for the
/// FE solver, InstabilityError when the run goes unstable (exit 3), std::runtime_error otherwise.
nlohmann::json run_fem_plugin(const Scene& scene, const RunOptions& options);

/// Prints "mapped: PATH" to stderr for every shared object in /proc/self/maps (the hidden option
/// `sphfem --debug-mapped-libraries ...`: tests check that an SPH run never maps libdeal.II).
void print_mapped_libraries();

}  // namespace sphfem::app
