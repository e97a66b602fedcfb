#include "apps/install_paths.h"

#include <spawn.h>
#include <sys/wait.h>

#include <cstdlib>

#include <fmt/format.h>

#include "cases/case_reader.h"

// Set by apps/CMakeLists.txt from GNUInstallDirs (relative to the prefix) and the source tree.
#ifndef SPHFEM_INSTALL_BINDIR
#define SPHFEM_INSTALL_BINDIR "bin"
#endif
#ifndef SPHFEM_INSTALL_DATADIR
#define SPHFEM_INSTALL_DATADIR "share/sphfem"
#endif

extern char** environ;

namespace sphfem::app {

namespace fs = std::filesystem;

namespace {

bool has_cases(const fs::path& d)
{
  std::error_code ec;
  return fs::is_directory(d / "cases", ec);
}

/// <prefix> of an install: the executable's directory with SPHFEM_INSTALL_BINDIR's components removed.
fs::path install_prefix()
{
  fs::path dir = executable_path().parent_path();
  for (const auto& part : fs::path(SPHFEM_INSTALL_BINDIR)) {
    (void)part;
    dir = dir.parent_path();
  }
  return dir;
}

}  // namespace

fs::path executable_path()
{
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot resolve /proc/self/exe: " + ec.message());
  return p;
}

fs::path data_dir()
{
  if (const char* env = std::getenv("SPHFEM_DATA_DIR"); env && *env) {
    if (!has_cases(env))
      throw CaseError(fmt::format("SPHFEM_DATA_DIR={}: expected a directory holding cases/, reports/ and scripts/ "
                                  "(an install's <prefix>/{})",
                                  env, SPHFEM_INSTALL_DATADIR));
    return fs::path(env);
  }
  std::vector<fs::path> tried{install_prefix() / SPHFEM_INSTALL_DATADIR};
#ifdef SPHFEM_SOURCE_DIR
  tried.emplace_back(SPHFEM_SOURCE_DIR);
#endif
  for (const auto& d : tried)
    if (has_cases(d)) return d.lexically_normal();
  std::string list;
  for (const auto& d : tried) list += "\n  " + d.string();
  throw CaseError("no sphfem data directory (cases/, reports/, scripts/) found; tried:" + list +
                  "\nset SPHFEM_DATA_DIR to <prefix>/" SPHFEM_INSTALL_DATADIR " of an install");
}

std::string shipped_case_path(const std::string& path)
{
  const fs::path p(path);
  if (p.is_absolute() || fs::exists(p)) return path;
  try {
    const fs::path installed = data_dir() / p;
    if (fs::exists(installed)) return installed.string();
  } catch (const CaseError&) {  // no data directory: the caller's error names the path asked for
  }
  return path;
}

std::string python_interpreter()
{
  if (const char* env = std::getenv("SPHFEM_PYTHON"); env && *env) return env;
#ifdef SPHFEM_CONFIGURED_PYTHON
  if (fs::exists(SPHFEM_CONFIGURED_PYTHON)) return SPHFEM_CONFIGURED_PYTHON;
#endif
  return "/usr/bin/python3";
}

int run_program(const std::vector<std::string>& args)
{
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0)
    throw std::runtime_error(fmt::format("cannot start '{}'", args[0]));
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) throw std::runtime_error(fmt::format("waiting for '{}' failed", args[0]));
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

}  // namespace sphfem::app
