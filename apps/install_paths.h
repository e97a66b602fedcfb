// Where an installed (or build-tree) sphfem finds its data and plugins: the one place for this
// path logic (issue 16 item 3). The install layout (GNUInstallDirs, top CMakeLists.txt) mirrors
// the source tree under the data directory, so every script that finds files relative to itself
// (reports/fluids.py: ../cases, scripts/mms_study.py: cwd = ..) works in both:
//   <prefix>/bin/sphfem
//   <prefix>/share/sphfem/{cases,reports,scripts}      data_dir()
//   <prefix>/lib/sphfem/                                the FE plugin (apps/fem_plugin.h: fem_plugin_search_path)
//   <prefix>/share/doc/sphfem/                          README.md, docs/*.md
// Lookup order of data_dir(): the SPHFEM_DATA_DIR environment variable (an error when it names a
// directory without cases/), <exe>/<relative path from bindir to datadir>, then the source tree
// this executable was built from (a build tree, never installed). The executable's path is
// /proc/self/exe, so a symlink to sphfem or a relocated prefix still finds its own share/.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace sphfem::app {

/// The running executable (/proc/self/exe, symlinks resolved).
std::filesystem::path executable_path();

/// The directory holding cases/, reports/ and scripts/ (see above). Throws CaseError when
/// SPHFEM_DATA_DIR is set to a directory without cases/, or when no candidate has cases/ (the
/// message lists the candidates tried).
std::filesystem::path data_dir();

/// A shipped case named relative to the data directory ("cases/taylor_bar/case.toml", the defaults of
/// `sphfem bench`): the path itself when it exists from the working directory (a source checkout),
/// else data_dir() / path when that exists (an install run from anywhere), else the path unchanged
/// so that the error reading it names what was asked for.
std::string shipped_case_path(const std::string& path);

/// The python interpreter for reports/*.py: SPHFEM_PYTHON from the environment, else the one
/// CMake found at configure time (with matplotlib and numpy), else /usr/bin/python3.
std::string python_interpreter();

/// Runs args[0] (searched in PATH) with args and the current environment; returns its exit status
/// (1 when it died of a signal). For the commands that run the installed scripts or this executable.
int run_program(const std::vector<std::string>& args);

}  // namespace sphfem::app
