#include "io/run_checkpoint.h"

#include <sstream>

#include <fmt/format.h>

#include "io/build_info.h"
#include "io/run_info.h"
#include "io/solid_recorder.h"

namespace sphfem::io {

std::string resolved_text(const Scene& scene)
{
  std::ostringstream os;
  os << scene.resolved;
  return os.str();
}

nlohmann::json checkpoint_meta(const RunOptions& opt, const Scene& scene, const std::string& solver, long step,
                               double time, int ranks)
{
  return {{"format", "sphfem checkpoint"},
          {"build", build_info().id()},
          {"solver", solver},
          {"physics", scene.physics},
          {"dimension", scene.dimension},
          {"case_file", scene.file},
          {"case_text", opt.case_text},
          {"overrides", opt.overrides},
          {"resolved", resolved_text(scene)},
          {"step", step},
          {"time_s", time},
          {"ranks", ranks}};
}

nlohmann::json read_checkpoint_meta(const CheckpointReader& ck)
{
  std::string text;
  StateArchive ar(ck);
  ar.field("meta", text);
  try {
    nlohmann::json j = nlohmann::json::parse(text);
    for (const char* key : {"build", "solver", "case_file", "case_text", "overrides", "resolved"})
      if (!j.contains(key)) throw CaseError(fmt::format("checkpoint {}: meta has no '{}'", ck.path(), key));
    return j;
  } catch (const nlohmann::json::exception& e) {
    throw CaseError(fmt::format("checkpoint {}: malformed meta section: {}", ck.path(), e.what()));
  }
}

void check_checkpoint_origin(const CheckpointReader& ck, const nlohmann::json& meta, const std::string& solver)
{
  const std::string build = meta["build"].get<std::string>();
  if (build != build_info().id())
    throw CaseError(fmt::format("checkpoint {}: written by another build (\"{}\"); this sphfem is \"{}\": a restart "
                                "must run the build that wrote the checkpoint, or the run must start again",
                                ck.path(), build, build_info().id()));
  if (meta["solver"].get<std::string>() != solver)
    throw CaseError(fmt::format("checkpoint {}: written by --solver {}, this run is --solver {}", ck.path(),
                                meta["solver"].get<std::string>(), solver));
}

void check_checkpoint_case(const CheckpointReader& ck, const nlohmann::json& meta, const Scene& scene)
{
  const std::string stored = meta["resolved"].get<std::string>(), given = resolved_text(scene);
  if (stored == given) return;
  std::istringstream a(stored), b(given);
  std::string la, lb;
  int line = 0;
  while (true) {
    ++line;
    const bool ga = static_cast<bool>(std::getline(a, la)), gb = static_cast<bool>(std::getline(b, lb));
    if (!ga) la = "(end)";
    if (!gb) lb = "(end)";
    if (la != lb || (!ga && !gb)) break;
  }
  throw CaseError(fmt::format("checkpoint {}: of another case: the checkpoint ran {} whose resolved case differs from "
                              "{} at line {}: \"{}\" against \"{}\"",
                              ck.path(), meta["case_file"].get<std::string>(), scene.file, line, la, lb));
}

void archive_loop(StateArchive& ar, LoopPosition& p, StepControllerState& c)
{
  ar.field("loop.position", p);
  ar.field("loop.controller", c);
}

void finish_run(const RunOptions& opt, const std::string& solver, nlohmann::json& j, const LoopResult& loop,
                double wall_s, const std::string& details)
{
  j["peak_rss_bytes"] = peak_rss_bytes();
  j["machine"] = machine_description();
  update_summary(opt.out_dir, solver, j);
  if (!opt.quiet)
    fmt::print("{}: {} in {:.2f} s (set-up {:.2f} s, steps {:.2f} s, output {:.2f} s), {}\n", solver, loop.status,
               wall_s, j["setup_s"].get<double>(), loop.step_s, loop.output_s, details);
  if (loop.status == "unstable") throw InstabilityError(loop.message);
}

}  // namespace sphfem::io
