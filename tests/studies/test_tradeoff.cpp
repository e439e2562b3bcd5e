// sphdisc tradeoff on a tiny version of the default scene (h = 0.02, to t = 2,
// quick ladder): the table is complete, the reference row has zero error and
// map correlation 1, the Pareto front holds the reference, the plot is a PNG.
#include <gtest/gtest.h>

#include "common/csv.hpp"
#include "common/process.hpp"

#include <algorithm>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sphdisc/error.hpp"
#include "sphdisc/studies/tradeoff.hpp"

namespace fs = std::filesystem;
using namespace sphdisc::studies;

namespace {
using test::read_csv;
}  // namespace

TEST(Tradeoff, LadderShapes) {
  const auto q = make_ladder("quick", 0.01, 0.3);
  ASSERT_EQ(q.size(), 7u);
  EXPECT_DOUBLE_EQ(q[0].courant, 0.15);  // the reference: smallest step, finest h
  for (const auto& e : q) EXPECT_GE(e.h, q[0].h);
  const auto f = make_ladder("full", 0.01, 0.3);
  ASSERT_EQ(f.size(), 20u);
  for (const auto& e : f) EXPECT_GE(e.h, f[0].h);
  EXPECT_THROW(make_ladder("medium", 0.01, 0.3), sphdisc::InputError);
  // Every scheme is named, reference global; the h = h0, C0 rung has both.
  EXPECT_EQ(q[0].stepping, "global");
  EXPECT_EQ(q[1].stepping, "global");
  EXPECT_EQ(q[2].stepping, "block");
  EXPECT_EQ(q[1].overrides(0.3, 0.25, 0.3, 0.02).back(), "time.stepping=\"global\"");
  EXPECT_EQ(q[2].overrides(0.3, 0.25, 0.3, 0.02).back(), "time.stepping=\"block\"");
  // The adaptive-h rung: block steps, the smoothing mode and its neighbour number.
  const auto ad = q.back().overrides(0.3, 0.25, 0.3, 0.02);
  EXPECT_EQ(q.back().neighbours, 12);
  EXPECT_NE(std::find(ad.begin(), ad.end(), "sph.smoothing=\"adaptive\""), ad.end());
  EXPECT_NE(std::find(ad.begin(), ad.end(), "sph.target_neighbours=12"), ad.end());
  EXPECT_EQ(ad.back(), "time.stepping=\"block\"");
  const auto fixed = q[1].overrides(0.3, 0.25, 0.3, 0.02);
  EXPECT_NE(std::find(fixed.begin(), fixed.end(), "sph.smoothing=\"fixed\""), fixed.end());
}

TEST(Tradeoff, RefusesThePaperLayoutUnlessAskedFor) {
  // Its h rungs would compare streams of different width and mass flux.
  const std::string paper = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/lanzafame2003-inviscid.toml";
  const fs::path out = test::scratch_path("paper");
  try {
    run_tradeoff(paper, TradeoffOptions{}, out.string());
    ADD_FAILURE() << "a paper-layout scene was laddered";
  } catch (const sphdisc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("[injection] layout: the tradeoff ladder needs \"nozzle\""),
              std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));  // refused before anything was written
}

TEST(Tradeoff, Measures) {
  EXPECT_DOUBLE_EQ(correlation({1, 2, 3}, {2, 4, 6}), 1.0);
  EXPECT_DOUBLE_EQ(correlation({1, 2, 3}, {3, 2, 1}), -1.0);
  EXPECT_DOUBLE_EQ(profiles_l1({1, 0, 0, 1}, {0, 1, 0, 1}, 0.5, 2), 0.5);
  std::vector<TradeoffRow> rows(3);
  rows[0].wall_s = 10, rows[0].error = 0;
  rows[1].wall_s = 1, rows[1].error = 0.1;
  rows[2].wall_s = 2, rows[2].error = 0.2;  // slower and worse than rows[1]
  mark_pareto(rows);
  EXPECT_TRUE(rows[0].pareto);
  EXPECT_TRUE(rows[1].pareto);
  EXPECT_FALSE(rows[2].pareto);
}

TEST(Tradeoff, QuickLadderEndToEnd) {
  const fs::path out = test::scratch_path("quick");
  const auto run = test::run_sphdisc(std::string("tradeoff ") + SPHDISC_SOURCE_DIR + "/data/scenes/default.toml --out " +
                                     out.string() + " --ladder quick --end 2 --set sph.h=0.02 --quiet");
  ASSERT_EQ(run.rc, 0) << run.err;
  const auto rows = read_csv(out / "tradeoff.csv");
  ASSERT_EQ(rows.size(), 8u);  // header + 7 runs
  const auto& head = rows[0];
  auto col = [&](const std::string& name) {
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return std::size_t{0};
  };
  for (std::size_t r = 1; r < rows.size(); ++r) {
    ASSERT_EQ(rows[r].size(), head.size()) << "row " << r;
    EXPECT_GT(std::stod(rows[r][col("wall_s")]), 0.0);
    EXPECT_GT(std::stoul(rows[r][col("particles")]), 0ul);
    for (const char* c : {"line_l1", "map_corr", "r_mean_err", "mdot_err", "error"})
      EXPECT_TRUE(std::isfinite(std::stod(rows[r][col(c)]))) << c << " row " << r;
  }
  EXPECT_EQ(rows[1][col("reference")], "1");
  EXPECT_DOUBLE_EQ(std::stod(rows[1][col("line_l1")]), 0.0);
  EXPECT_DOUBLE_EQ(std::stod(rows[1][col("map_corr")]), 1.0);
  EXPECT_DOUBLE_EQ(std::stod(rows[1][col("r_mean_err")]), 0.0);
  EXPECT_DOUBLE_EQ(std::stod(rows[1][col("mdot_err")]), 0.0);
  EXPECT_DOUBLE_EQ(std::stod(rows[1][col("error")]), 0.0);
  EXPECT_EQ(rows[1][col("pareto")], "1");
  // A coarser run differs from the reference.
  EXPECT_GT(std::stod(rows[6][col("line_l1")]), 0.0);
  // The adaptive-h rung ran as one and differs from the fixed-h reference.
  EXPECT_EQ(rows[7][col("neighbours")], "12");
  EXPECT_GT(std::stod(rows[7][col("line_l1")]), 0.0);
  std::ifstream png(out / "tradeoff.png", std::ios::binary);
  char sig[8] = {};
  png.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
  EXPECT_FALSE(fs::exists(out / "runs"));
  // The table reads back: the plot is re-drawn from it, and a damaged table is
  // refused with one line naming the file and line.
  const auto replot =
      test::run_sphdisc("tradeoff --replot " + (out / "tradeoff.csv").string() + " --out " + (out / "again.png").string());
  EXPECT_EQ(replot.rc, 0) << replot.err;
  EXPECT_TRUE(fs::exists(out / "again.png"));
  {
    std::ofstream bad(out / "bad.csv");
    bad << "name,h,courant,kernel,stepping,wall_s,error,pareto\nx,0.01,0.3,m4,block,abc,0,1\n";
  }
  const auto refuse =
      test::run_sphdisc("tradeoff --replot " + (out / "bad.csv").string() + " --out " + (out / "bad.png").string());
  EXPECT_EQ(refuse.rc, 2);
  EXPECT_NE(refuse.err.find("bad.csv: line 2: column wall_s: expected a number"), std::string::npos) << refuse.err;
  EXPECT_FALSE(fs::exists(out / "bad.png"));
}
