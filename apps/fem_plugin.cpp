#include "apps/fem_plugin.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

#include <dlfcn.h>
#include <fmt/format.h>

#include "cases/case_reader.h"
#include "cases/run_control.h"
#include "cases/scene.h"
#include "fem_reference/fem_plugin_abi.h"
#include "io/build_info.h"

namespace sphfem::app {

namespace fs = std::filesystem;

namespace {

constexpr const char* kPluginFile = "libsphfem_fem_plugin.so";

/// The plugin's table, opened once per process (never closed: deal.II's static objects live
/// until exit). Throws CaseError naming what is wrong.
const sphfem_fem_plugin& open_plugin()
{
  static const sphfem_fem_plugin* table = nullptr;
  if (table) return *table;
  require_fem_plugin();
  const std::string path = find_fem_plugin();
  // RTLD_LAZY, as a linked library is bound: RTLD_NOW would bind every symbol of libdeal.II and its
  // dependencies up front (measured: +0.26 s per FE run); the plugin is linked with --no-undefined,
  // so its own references are checked when it is built. RTLD_GLOBAL: deal.II's dependencies (MPI's
  // components open their own plugins) see one global scope, as when linked, and it measured 35 ms
  // cheaper than RTLD_LOCAL per FE run. The plugin exports only its entry point (-Wl,--exclude-libs,ALL
  // hides its copies of the project's libraries, -Bsymbolic binds them to themselves), so nothing of
  // it interposes on the executable's own copies.
  void* handle = ::dlopen(path.c_str(), RTLD_LAZY | RTLD_GLOBAL);
  if (!handle) throw CaseError(fmt::format("--solver fem: cannot open the FE reference plugin: {}", ::dlerror()));
  auto entry = reinterpret_cast<sphfem_fem_plugin_entry_fn>(::dlsym(handle, SPHFEM_FEM_PLUGIN_ENTRY));
  if (!entry) throw CaseError(fmt::format("--solver fem: {} has no entry point {}", path, SPHFEM_FEM_PLUGIN_ENTRY));
  const sphfem_fem_plugin* t = entry();
  const std::string mine = io::build_info().id();
  if (t->abi_version != SPHFEM_FEM_PLUGIN_ABI || t->scene_size != sizeof(Scene) ||
      t->run_options_size != sizeof(RunOptions) || mine != t->build_id)
    throw CaseError(fmt::format("--solver fem: the FE reference plugin {} is from another build (plugin ABI {}, "
                                "build {}; this sphfem: ABI {}, build {}); rebuild or reinstall both together",
                                path, t->abi_version, t->build_id, SPHFEM_FEM_PLUGIN_ABI, mine));
  table = t;
  return *table;
}

struct Texts {
  std::string summary, error;
};

}  // namespace

std::vector<std::string> fem_plugin_search_path()
{
  if (const char* dir = std::getenv("SPHFEM_PLUGIN_DIR"); dir && *dir) return {(fs::path(dir) / kPluginFile).string()};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return {(exe.parent_path().parent_path() / SPHFEM_PLUGIN_SUBDIR / kPluginFile).lexically_normal().string()};
}

std::string find_fem_plugin()
{
  for (const auto& p : fem_plugin_search_path())
    if (fs::is_regular_file(p)) return p;
  return "";
}

void require_fem_plugin()
{
  if (!find_fem_plugin().empty()) return;
  std::string tried;
  for (const auto& p : fem_plugin_search_path()) tried += (tried.empty() ? "" : ", ") + p;
#ifdef SPHFEM_HAVE_DEALII
  throw CaseError(fmt::format("--solver fem: the FE reference plugin {} is missing (looked for {}); rebuild the "
                              "target sphfem_fem_plugin, or set SPHFEM_PLUGIN_DIR to its directory",
                              kPluginFile, tried));
#else
  throw CaseError(fmt::format("--solver fem: this sphfem was built without deal.II, and no FE reference plugin "
                              "was found (looked for {}); install libdeal.ii-dev and rebuild",
                              tried));
#endif
}

nlohmann::json run_fem_plugin(const Scene& scene, const RunOptions& options)
{
  const sphfem_fem_plugin& plugin = open_plugin();
  Texts texts;
  const auto keep_summary = [](void* c, const char* s) { static_cast<Texts*>(c)->summary = s; };
  const auto keep_error = [](void* c, const char* s) { static_cast<Texts*>(c)->error = s; };
  switch (plugin.run_solid(&scene, &options, keep_summary, keep_error, &texts)) {
    case sphfem_fem_ok: return nlohmann::json::parse(texts.summary);
    case sphfem_fem_case_error: throw CaseError(texts.error);
    case sphfem_fem_unstable: throw InstabilityError(texts.error);
    default: throw std::runtime_error(texts.error);
  }
}

void print_mapped_libraries()
{
  std::ifstream maps("/proc/self/maps");
  std::set<std::string> seen;
  for (std::string line; std::getline(maps, line);) {
    const auto slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    if (path.find(".so") != std::string::npos && seen.insert(path).second) fmt::print(stderr, "mapped: {}\n", path);
  }
}

}  // namespace sphfem::app
