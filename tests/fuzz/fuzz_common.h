// Shared pieces of the libFuzzer harnesses (tests/fuzz/README.md). The readers under test take a
// path, as the command line gives them one: each input is written to a per-process scratch file
// (TMPDIR, default /tmp) and the reader is run on it.
//
// Contract checked by every harness: the reader either returns or throws the project's own
// rejection type (CaseError, CompareError), whose message names the file. Any other exception
// (std::invalid_argument from a bare std::stod, std::out_of_range from .at(), a toml++ error that
// was not translated, ...) is a bug: the harness prints it and aborts, which libFuzzer records as a
// crash with the input that caused it. ASan/UBSan findings abort by themselves.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>
#include <typeinfo>

#include <unistd.h>

namespace sphfem::fuzz {

/// Path of this process's scratch file with the given extension (the PVD reader resolves the
/// frames' paths against its folder, so the extension and folder are those of a real output).
inline std::string scratch_path(const char* extension)
{
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir && *dir ? dir : "/tmp") + "/sphfem_fuzz_" + std::to_string(::getpid()) + extension;
}

/// Writes the input to `path` (overwriting the previous one).
inline void write_input(const std::string& path, const std::uint8_t* data, std::size_t size)
{
  std::ofstream os(path, std::ios::binary | std::ios::trunc);
  os.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!os) {
    std::fprintf(stderr, "fuzz: cannot write the scratch file %s\n", path.c_str());
    std::abort();
  }
}

/// An exception that is not the reader's clean rejection: report and abort (a libFuzzer crash).
[[noreturn]] inline void unexpected(const char* harness, const std::exception& e)
{
  std::fprintf(stderr, "%s: the reader threw %s, not its rejection type: %s\n", harness, typeid(e).name(), e.what());
  std::abort();
}

}  // namespace sphfem::fuzz
