// The C entry point of the FE reference plugin (issue 13 item 5).
//
// Why a plugin: libdeal.II and what it pulls in (MPI, PETSc, Trilinos, Boost, TBB, ...) cost about
// 0.35 s of dynamic loading at every start of a process that links it. `sphfem` therefore does not
// link fem_reference/: it opens libsphfem_fem_plugin.so with dlopen only when a run asks for the FE
// solver (`sphfem run --solver fem`), so every other command and every SPH run starts without
// deal.II (apps/fem_plugin.cpp finds and opens it; tests/unit/test_fem_plugin.cpp checks both).
//
// The boundary: one C function, SPHFEM_FEM_PLUGIN_ENTRY, returning a table. The scene and the run
// options cross it as the C++ objects themselves (const sphfem::Scene*, const sphfem::RunOptions*):
// both sides are compiled from the same headers in the same build, so a field added to RunOptions
// or Scene needs no change here. What guards against a plugin from another build (an old install,
// a stale build tree) is the table's abi_version, sizeof(Scene), sizeof(RunOptions) and build_id
// (io::build_info().id(): commit, compiler, build type, flags), all checked by the loader before
// the first call. No exception crosses the boundary: the plugin catches them and returns a status
// with the message (CaseError -> 2, InstabilityError -> 3, anything else -> 1), and the loader
// rethrows CaseError / InstabilityError, so the exit codes and messages are those of a linked
// solver. The plugin's summary entry comes back as JSON text.
#pragma once

#include <cstddef>

namespace sphfem {
struct Scene;
struct RunOptions;
}  // namespace sphfem

extern "C" {

/// Bumped when the table below changes shape.
#define SPHFEM_FEM_PLUGIN_ABI 1
/// The name dlsym looks up.
#define SPHFEM_FEM_PLUGIN_ENTRY "sphfem_fem_plugin_v1"

/// Status of run_solid: the CLI exit codes of apps/commands.h.
enum sphfem_fem_status { sphfem_fem_ok = 0, sphfem_fem_internal_error = 1, sphfem_fem_case_error = 2, sphfem_fem_unstable = 3 };

/// Receives a NUL-terminated text (the summary JSON, or the error message) during the call.
typedef void (*sphfem_text_sink)(void* context, const char* text);

struct sphfem_fem_plugin {
  int abi_version;               ///< SPHFEM_FEM_PLUGIN_ABI of the plugin's build
  const char* build_id;          ///< io::build_info().id() of the plugin's build
  std::size_t scene_size;        ///< sizeof(sphfem::Scene) in the plugin's build
  std::size_t run_options_size;  ///< sizeof(sphfem::RunOptions) in the plugin's build
  /// fem::run_fem_solid<scene->dimension>(*scene, *options): on success the summary entry (JSON) to
  /// `summary`, otherwise the exception's message to `error`; returns a sphfem_fem_status.
  int (*run_solid)(const sphfem::Scene* scene, const sphfem::RunOptions* options, sphfem_text_sink summary,
                   sphfem_text_sink error, void* context);
};

typedef const sphfem_fem_plugin* (*sphfem_fem_plugin_entry_fn)(void);

}  // extern "C"
