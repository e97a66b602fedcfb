// sphfem validate [--force] [--cases NAME,...] [--outputs DIR] [--report-out DIR]
// sphfem report [--outputs DIR] [--out DIR]
// What `make validate` (scripts/validate.sh) and reports/make_report.py do, from an install:
// both run the installed script itself (<data>/scripts/validate.sh, <data>/reports/make_report.py;
// apps/install_paths.h finds <data>), so the validation logic lives in one place. Output paths are
// relative to the caller's directory; the script's exit status is the command's.
#include <cstdlib>
#include <memory>

#include <fmt/format.h>

#include "apps/commands.h"
#include "apps/install_paths.h"
#include "cases/case_reader.h"

namespace sphfem::app {

namespace {

void require_file(const std::filesystem::path& p)
{
  if (!std::filesystem::exists(p))
    throw CaseError(fmt::format("{}: no such file (the data directory {} is incomplete: reinstall, or set "
                                "SPHFEM_DATA_DIR)",
                                p.string(), data_dir().string()));
}

}  // namespace

void add_validate_command(CLI::App& app)
{
  struct Args {
    bool force = false;
    std::string cases, outputs = "outputs", report_out = "reports/out";
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "validate", "Run the validation cases and studies (reusing finished runs) and write the report (make validate)");
  cmd->add_flag("--force", a->force, "rerun every run and study");
  cmd->add_option("--cases", a->cases,
                  "only these shipped cases (comma-separated), their comparison and the report; no studies");
  cmd->add_option("--outputs", a->outputs, "directory of the run outputs")->capture_default_str();
  cmd->add_option("--report-out", a->report_out, "directory of the report")->capture_default_str();
  cmd->callback([a] {
    const auto data = data_dir();
    const auto script = data / "scripts" / "validate.sh";
    require_file(script);
    setenv("SPHFEM_BIN", executable_path().c_str(), 1);
    setenv("SPHFEM_DATA_DIR", data.c_str(), 1);
    setenv("SPHFEM_PYTHON", python_interpreter().c_str(), 1);
    setenv("OUTPUTS", a->outputs.c_str(), 1);
    setenv("REPORT_OUT", a->report_out.c_str(), 1);
    std::vector<std::string> args{"bash", script.string()};
    if (a->force) args.emplace_back("--force");
    if (!a->cases.empty()) args.insert(args.end(), {"--cases", a->cases});
    if (const int rc = run_program(args); rc != 0) throw ExitWith{rc};
  });
}

void add_report_command(CLI::App& app)
{
  struct Args {
    std::string outputs = "outputs", out = "reports/out";
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("report", "Regenerate the HTML report from the outputs (reports/make_report.py)");
  cmd->add_option("--outputs", a->outputs, "directory of the run outputs")->capture_default_str();
  cmd->add_option("--out", a->out, "directory of the report")->capture_default_str();
  cmd->callback([a] {
    const auto script = data_dir() / "reports" / "make_report.py";
    require_file(script);
    if (const int rc = run_program({python_interpreter(), script.string(), "--outputs", a->outputs, "--out", a->out});
        rc != 0)
      throw ExitWith{rc};
  });
}

}  // namespace sphfem::app
