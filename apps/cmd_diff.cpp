// sphfem diff RUN GOLD [--tolerances FILE] [--show N]
// A run directory's outputs against stored gold outputs (tests/gold/<case>/, compare/gold_diff.h):
// prints every quantity outside its tolerance (file, column, row, run and gold value, abs and rel
// difference, the tolerance) and exits 4 when any differs (0: all within tolerance, 2: bad input).
#include <memory>

#include <fmt/format.h>

#include "apps/commands.h"
#include "apps/option_checks.h"
#include "cases/case_reader.h"
#include "compare/gold_diff.h"
#include "compare/series.h"

namespace sphfem::app {

namespace {

struct DiffArgs {
  std::string run_dir, gold_dir, tolerances;
  std::size_t show = 3;
  bool verbose = false;
};

void diff(const DiffArgs& a)
{
  compare::GoldDiffResult r;
  try {
    r = compare::diff_against_gold(a.run_dir, a.gold_dir, a.tolerances, a.show);
  } catch (const compare::CompareError& e) {
    throw CaseError(e.what());
  }
  for (const auto& q : r.quantities) {
    const auto& t = q.quantity;
    if (a.verbose && !q.differs())
      fmt::print("diff: ok      {} {}: {} values, max |d| {:.3e}, max rel {:.3e} (tolerance abs {:.3e}, rel {:.3e})\n",
                 t.file, t.name, q.values, q.max_abs, q.max_rel, t.abs, t.rel);
    if (!q.differs()) continue;
    if (!q.count_mismatch.empty()) fmt::print("diff: DIFFERS {} {}: {}\n", t.file, t.name, q.count_mismatch);
    if (q.outside > 0)
      fmt::print("diff: DIFFERS {} {}: {} of {} values outside tolerance (abs {:.3e}, rel {:.3e}; measured spread "
                 "abs {:.3e}, rel {:.3e})\n",
                 t.file, t.name, q.outside, q.values, t.abs, t.rel, t.spread_abs, t.spread_rel);
    for (const auto& d : q.shown)
      fmt::print("diff:   {} {}{}{}: run {:.12e} gold {:.12e} |d| {:.3e} rel {:.3e}\n", t.file, t.name,
                 d.where.empty() ? "" : " ", d.where, d.run, d.gold, d.abs_diff, d.rel_diff);
  }
  const std::size_t n = r.differing();
  if (n == 0) {
    fmt::print("diff: {} against {}: all {} quantities within tolerance ({})\n", a.run_dir, a.gold_dir,
               r.quantities.size(), r.tolerances);
    return;
  }
  fmt::print("diff: {} against {}: {} of {} quantities outside tolerance ({})\n", a.run_dir, a.gold_dir, n,
             r.quantities.size(), r.tolerances);
  throw ExitWith{differs};
}

}  // namespace

void add_diff_command(CLI::App& app)
{
  auto args = std::make_shared<DiffArgs>();
  CLI::App* cmd = app.add_subcommand(
      "diff", "Compare a run directory with gold outputs (tests/gold/<case>/); exit 4 when a quantity differs");
  cmd->add_option("run", args->run_dir, "run directory (sphfem run --out RUN, then sphfem compare RUN)")->required();
  cmd->add_option("gold", args->gold_dir, "gold directory holding the reference files and tolerances.toml")
      ->required();
  cmd->add_option("--tolerances", args->tolerances, "tolerances file (default GOLD/tolerances.toml)");
  cmd->add_option("--show", args->show, "differing values printed per quantity (and the worst)")
      ->check(non_negative_integer)
      ->capture_default_str();
  cmd->add_flag("--verbose", args->verbose, "also print the quantities within tolerance");
  cmd->callback([args] { diff(*args); });
}

}  // namespace sphfem::app
