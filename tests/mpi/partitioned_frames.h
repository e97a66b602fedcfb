// The partitioned frames of one solver on the cylinder (issue 14 item 3), shared by the SPH and FE
// MPI tests: runs serially (the 1-rank reference; that `mpirun -np 1` writes the serial files byte
// for byte is test_sph_identity.cpp's and fem_compare_ranks.py's) and on 2 and 3 ranks at the
// cylinder's CI spacing (0.16 m, the gold level, tests/gold/oscillating_cylinder/commands), then checks
//   - the layout: per frame one .pvtu naming one piece per rank, every piece present, the .pvd
//     listing the .pvtu files, case.resolved.toml once, no temporaries left;
//   - every frame read through the compare reader (its pieces merged, a node on a partition
//     interface once) is the 1-rank frame in every bit (series_equal.h);
//   - `sphfem compare` of the 2-rank run against the 1-rank run reports zero difference (centreline,
//     tip history and every field's L2 and Linf, the expectation being that the frames are the same);
//   - `sphfem score` of the 2-rank run (its series as RESULTS and as the reference) gives the serial
//     run's scalars bit for bit;
//   - a missing piece makes `sphfem compare` exit 2 naming the piece's file.
#pragma once

#include <filesystem>

#include <gtest/gtest.h>

#include "mpi_run.h"
#include "series_equal.h"

namespace sphfem::mpitest {

inline void check_partitioned_frames(const std::string& solver)
{
  namespace fs = std::filesystem;
  const std::string case_file = std::string(SPHFEM_SOURCE_DIR) + "/cases/oscillating_cylinder/case.toml";
  auto dir = [&](int ranks) { return (fs::current_path() / fmt::format("pieces_{}_np{}", solver, ranks)).string(); };
  for (int ranks = 1; ranks <= 3; ++ranks) {
    const std::string out = dir(ranks);
    fs::remove_all(out);
    const std::string args = fmt::format("run {} --solver {} --quiet --out {} --set discretisation.spacing=0.16",
                                         case_file, solver, out);
    ASSERT_EQ(run_sphfem(ranks == 1 ? 0 : ranks, args, out + ".log"), 0) << read_text(out + ".log");
  }
  const std::string ref = dir(1);
  const compare::Series serial = compare::read_pvd(ref + "/" + solver + "/frames/" + solver + ".pvd");
  ASSERT_GT(serial.size(), 2u);
  EXPECT_EQ(fs::path(serial.files[0]).extension(), ".vtu");  // one rank: the serial layout
  for (int ranks = 2; ranks <= 3; ++ranks) {
    const std::string run = dir(ranks);
    const compare::Series s = compare::read_pvd(run + "/" + solver + "/frames/" + solver + ".pvd");
    ASSERT_EQ(s.size(), serial.size()) << run;
    std::size_t files = 0;
    for (const auto& e : fs::directory_iterator(run + "/" + solver + "/frames")) {
      ++files;
      EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
    }
    EXPECT_EQ(files, 1 + serial.size() * (1 + ranks)) << run << ": the .pvd, and per frame a .pvtu and its pieces";
    for (std::size_t k = 0; k < s.size(); ++k) {
      EXPECT_EQ(fs::path(s.files[k]).filename(), fmt::format("{}_{:05d}.pvtu", solver, k));
      const std::string pvtu = read_text(s.files[k]);
      for (int r = 0; r < ranks; ++r)
        EXPECT_NE(pvtu.find(fmt::format("<Piece Source=\"{}_{:05d}_{}.vtu\"/>", solver, k, r)), std::string::npos)
            << s.files[k];
    }
    EXPECT_TRUE(fs::exists(run + "/case.resolved.toml"));
    EXPECT_FALSE(fs::exists(run + "/" + solver + "/case.resolved.toml"));
    std::size_t frames = 0;
    EXPECT_EQ(series_difference(ref, run, solver, &frames), "") << run;
    EXPECT_EQ(frames, serial.size());
  }

  // sphfem compare, the 2-rank run against the 1-rank run, the same solver: zero difference.
  const std::string two = dir(2);
  const std::string cmp = fmt::format("compare {} --solver {} --reference {} --reference-dir {}", two, solver, solver, ref);
  ASSERT_EQ(run_sphfem(0, cmp, two + "_compare.log"), 0) << read_text(two + "_compare.log");
  const auto m = nlohmann::json::parse(read_text(two + "/metrics.json"));
  EXPECT_EQ(m.at("comparison"), "same node set, matched by node_id");
  EXPECT_EQ(m.at("nodes").get<std::size_t>(), serial.read(0).size());
  ASSERT_FALSE(m.at("centreline").at("times").empty());
  for (const auto& t : m.at("centreline").at("times")) EXPECT_EQ(t.at("max_distance_m").get<double>(), 0.0) << t;
  EXPECT_EQ(m.at("tip_history").at("max_distance_m").get<double>(), 0.0);
  ASSERT_FALSE(m.at("fields").empty());
  for (const auto& f : m.at("fields")) {
    EXPECT_EQ(f.at("l2_abs").get<double>(), 0.0) << f;
    EXPECT_EQ(f.at("linf_abs").get<double>(), 0.0) << f;
  }

  // sphfem score: the 2-rank run's series as RESULTS and as the reference run scores what the serial
  // run's does, every scalar in every bit.
  auto score = [&](const std::string& run) {
    const std::string out = run + "_score";
    const std::string args = fmt::format("score oscillating_cylinder {0}/{1}/frames/{1}.pvd --reference {0} "
                                         "--reference-solver {1} --out {2}",
                                         run, solver, out);
    EXPECT_EQ(run_sphfem(0, args, out + ".log"), 0) << read_text(out + ".log");
    return nlohmann::json::parse(read_text(out + "/score.json"));
  };
  const auto score_serial = score(ref), score_two = score(two);
  ASSERT_FALSE(score_serial.at("scalars").empty());
  EXPECT_EQ(score_two.at("scalars"), score_serial.at("scalars"));
  EXPECT_EQ(score_two.at("particles"), score_serial.at("particles"));

  // A piece missing: exit 2 (bad input), the message naming it. Frame 0 is read by every comparison
  // (the reference positions).
  const std::string three = dir(3);
  const std::string piece = fmt::format("{}/{}/frames/{}_00000_2.vtu", three, solver, solver);
  ASSERT_TRUE(fs::remove(piece));
  const std::string log = three + "_missing.log";
  EXPECT_EQ(run_sphfem(0, fmt::format("compare {} --solver {} --reference {} --reference-dir {}", three, solver, solver, ref), log), 2);
  EXPECT_NE(read_text(log).find(piece + "', is missing"), std::string::npos) << read_text(log);
}

}  // namespace sphfem::mpitest
