// sphfem describe CASE.toml: every key the case reads, with unit, meaning and resolved value.
#include <memory>

#include <fmt/format.h>

#include "apps/commands.h"
#include "cases/memory_estimate.h"
#include "cases/scene.h"

namespace sphfem::app {

void add_describe_command(CLI::App& app)
{
  auto file = std::make_shared<std::string>();
  auto sets = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand("describe", "List every key of a case with its unit, meaning and value");
  cmd->add_option("case", *file, "case file (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--set", *sets, "override a case key: section.key=value (repeatable)");
  cmd->callback([file, sets] {
    const Scene scene = load_scene(*file, *sets);
    fmt::print("# {} ({}): keys read, '*' = documented default\n", scene.file, scene.name);
    fmt::print("{:<32} {:<24} {:<8} {}\n", "key", "value", "unit", "meaning");
    for (const auto& r : scene.records)
      fmt::print("{:<32} {:<24} {:<8} {}{}\n", r.key, r.value, r.unit, r.meaning, r.defaulted ? " *" : "");
    // The memory preflight of `sphfem run` (cases/memory_estimate.h), per solver the case runs with.
    const AvailableMemory available = available_memory();
    for (const char* solver : scene.physics == "fluid" ? std::vector<const char*>{"sph"}
                                                       : std::vector<const char*>{"sph", "fem"}) {
      const MemoryEstimate e = estimate_memory(scene, solver);
      fmt::print("# memory ({}): estimated {}; available {} ({}){}\n", e.solver, e.describe(),
                 format_bytes(available.bytes), available.source, e.bytes > available.bytes ? ": does NOT fit" : "");
    }
  });
}

}  // namespace sphfem::app
