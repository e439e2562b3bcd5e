// `sphdisc structure` end to end: constructed snapshots written as HDF5 (the
// fixture), the app run on them, its CSV files and summary checked.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "common/csv.hpp"
#include "common/process.hpp"
#include "observe/snapshot_fixture.hpp"
#include "observe/structure_builders.hpp"

namespace fs = std::filesystem;
using sphdisc::test::SnapshotBuilder;

namespace {
constexpr double kPi = std::numbers::pi;

fs::path work_dir() { return ::test::scratch_root(); }

// A Keplerian annulus r_in..r_out with a Gaussian vertical profile of H/r = hr
// (quantile-sampled), temperature T.
SnapshotBuilder model(double r_in, double r_out, double hr, double T) {
  SnapshotBuilder b;
  b.s.time = 22.0;  // the paper's final time
  const double u = b.u_of_temperature(T);
  const int K = 40, A = 50;
  for (int k = 0; k < K; ++k)
    for (int a = 0; a < A; ++a) {
      const double g = sphdisc::test::normal_quantile((a + 0.5) / A);
      const double r = r_in + (r_out - r_in) * (k + 0.5) / K;
      b.add_kepler(r, 2 * kPi * ((a * 7 + k) % A + 0.5) / A, hr * r * g, u);
    }
  return b;
}

void write_diagnostics(const fs::path& p, double rate) {
  std::ofstream o(p);
  o << "time,particles,injected,accreted,ejected,accretion_rate,accretion_rate_g_s,total_mass\n";
  for (int i = 0; i <= 220; ++i) {
    const double t = 0.1 * i;
    o << t << ",100,0," << rate * t << ",0," << rate << "," << rate * 1.3e14 << ",1\n";
  }
}

int run(const std::string& args, std::string* err = nullptr) {
  const auto r = ::test::run_sphdisc("structure " + args);
  if (err) *err = r.err;
  return r.rc;
}

using ::test::slurp;

// key -> the cells after it, from a CSV whose first column is a key.
std::map<std::string, std::vector<std::string>> keyed(const fs::path& p) {
  std::map<std::string, std::vector<std::string>> m;
  auto rows = ::test::read_csv(p);
  for (std::size_t i = 1; i < rows.size(); ++i) {  // after the header
    auto& cells = rows[i];
    if (cells.empty()) continue;
    const std::string k = cells[0];
    cells.erase(cells.begin());
    m[k] = cells;
  }
  return m;
}
double val(const std::map<std::string, std::vector<std::string>>& m, const std::string& k, std::size_t col = 0) {
  auto it = m.find(k);
  if (it == m.end() || it->second.size() <= col) ADD_FAILURE() << "no " << k;
  return it == m.end() || it->second.size() <= col ? NAN : std::stod(it->second[col]);
}
}  // namespace

TEST(StructureApp, WritesCsvAndSummaryAndComparesTwoModels) {
  const auto d = work_dir();
  fs::create_directories(d / "inviscid");
  fs::create_directories(d / "viscous");
  // "Inviscid": small, thick, cooler; "viscous": larger, thinner, hotter (Sect. 4.2).
  sphdisc::test::TestParameters pa, pb;
  pa.texts["viscosity.alpha_ss"] = "0";
  pb.texts["viscosity.alpha_ss"] = "1";
  const auto a = model(0.10, 0.20, 0.10, 1e5), b = model(0.10, 0.30, 0.05, 2e5);
  sphdisc::test::write_test_snapshot((d / "inviscid" / "snap.h5").string(), a.s, pa);
  sphdisc::test::write_test_snapshot((d / "viscous" / "snap.h5").string(), b.s, pb);
  write_diagnostics(d / "inviscid" / "diagnostics.csv", 100.0);  // found beside the snapshot
  write_diagnostics(d / "viscous" / "diagnostics.csv", 200.0);
  const auto out = d / "out";
  std::string err;
  ASSERT_EQ(run((d / "inviscid" / "snap.h5").string() + " --out " + out.string() + " --compare " +
                    (d / "viscous" / "snap.h5").string(),
                &err),
            0)
      << err;

  for (const char* f : {"summary.txt", "summary.csv", "particles.csv", "classes.csv", "radial_mach_counts.csv",
                        "radial_mach_selections.csv", "profile.csv", "fits.csv", "azimuthal_mach_t.csv",
                        "shells.csv", "accretion.csv", "comparison.csv", "compare/summary.csv",
                        "compare/particles.csv"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  // Atomic writes leave no temporary files behind.
  for (const auto& e : fs::recursive_directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();

  const auto s = keyed(out / "summary.csv");
  EXPECT_EQ(val(s, "n_total"), 2000);
  EXPECT_EQ(val(s, "n_disc"), 2000);
  EXPECT_NEAR(val(s, "r_mean"), 0.15, 1e-9);
  EXPECT_NEAR(val(s, "j_slope"), 0.5, 1e-8);
  EXPECT_NEAR(val(s, "temperature_slope"), 0.0, 1e-8);
  EXPECT_NEAR(val(s, "alpha_ss"), 0.0, 0);
  EXPECT_NEAR(val(s, "r_eq23_printed"), 0.1999, 1e-9);
  EXPECT_NEAR(val(s, "accretion_rate_mean"), 100.0, 1e-9);
  EXPECT_NEAR(val(s, "accretion_time"), 22.0, 1e-9);
  // 50 quantile samples g = Phi^-1((a + 1/2)/50) per column: |g| takes 25 values
  // Phi^-1(0.5 + (m + 1/2)/50), each twice; the 90% point is sorted sample 45 of 50,
  // i.e. m = 22: |g| = Phi^-1(0.95) exactly, and theta_90 = atan(0.1 |g|).
  const double g90 = sphdisc::test::normal_quantile(0.5 + (22 + 0.5) / 50.0);
  EXPECT_NEAR(val(s, "opening_angle_deg"), 2 * std::atan(0.10 * g90) * 180 / kPi, 1e-6);

  const auto c = keyed(out / "comparison.csv");  // key -> A, B, B/A, label
  EXPECT_NEAR(val(c, "r_mean", 0), 0.15, 1e-9);
  EXPECT_NEAR(val(c, "r_mean", 1), 0.20, 1e-9);
  EXPECT_NEAR(val(c, "r_mean", 2), 0.20 / 0.15, 1e-8);
  EXPECT_NEAR(val(c, "alpha_ss", 1), 1.0, 0);                 // from B's /Parameters
  EXPECT_NEAR(val(c, "r_eq23_printed", 1), 0.2999, 1e-9);     // 0.1 alpha_ss more
  EXPECT_NEAR(val(c, "r_eq23_cubic_alpha", 1), 0.3, 1e-9);
  EXPECT_NEAR(val(c, "accretion_rate_mean", 2), 2.0, 1e-9);   // the viscous disc accretes twice as fast
  EXPECT_LT(val(c, "opening_angle_deg", 1), val(c, "opening_angle_deg", 0));  // thinner
  EXPECT_NEAR(val(c, "temperature_mean_K", 2), 2.0, 1e-6);

  const auto classes = keyed(out / "classes.csv");
  EXPECT_EQ(val(classes, "disc"), 2000);
  EXPECT_EQ(val(classes, "stream"), 0);
  const auto counts = keyed(out / "radial_mach_counts.csv");
  EXPECT_EQ(val(counts, "0.00-0.25", 2), 2000);  // lo, hi, count_all
  const auto sel = slurp(out / "radial_mach_selections.csv");
  EXPECT_EQ(sel.rfind("# sphdisc run ", 0), 0u);  // the run that wrote it, then the table
  EXPECT_NE(sel.find("\nselection,class,x,y,z,M_r\n"), std::string::npos);
  EXPECT_EQ(std::count(sel.begin(), sel.end(), '\n'), 2002);

  const auto text = slurp(out / "summary.txt");
  for (const char* want : {"Eq. 23 as printed", "cubic through the paper's 4 points", "mean disc radius", "full opening",
                           "Comparison", "B/A", "slope of log J", "disc mass (g)", "alpha_ss = 0 for Eq. 23, from "
                           "the snapshot's /Parameters"})
    EXPECT_NE(text.find(want), std::string::npos) << want << "\n" << text;

  // viscosity.enabled = false means the inviscid model whatever alpha_ss says.
  sphdisc::test::TestParameters off;
  off.texts["viscosity.enabled"] = "false";
  off.texts["viscosity.alpha_ss"] = "1";
  sphdisc::test::write_test_snapshot((d / "off.h5").string(), a.s, off);
  ASSERT_EQ(run((d / "off.h5").string() + " --out " + (d / "out3").string()), 0);
  EXPECT_NEAR(val(keyed(d / "out3" / "summary.csv"), "alpha_ss"), 0.0, 0);
  // --no-particle-files leaves out the per-particle files only.
  ASSERT_EQ(run((d / "off.h5").string() + " --out " + (d / "out4").string() + " --no-particle-files"), 0);
  EXPECT_FALSE(fs::exists(d / "out4" / "particles.csv"));
  EXPECT_FALSE(fs::exists(d / "out4" / "radial_mach_selections.csv"));
  EXPECT_TRUE(fs::exists(d / "out4" / "radial_mach_counts.csv"));
  EXPECT_TRUE(fs::exists(d / "out4" / "summary.txt"));

  // --alpha-ss overrides /Parameters.
  ASSERT_EQ(run((d / "inviscid" / "snap.h5").string() + " --out " + (d / "out2").string() + " --alpha-ss 0.5"), 0);
  EXPECT_NEAR(val(keyed(d / "out2" / "summary.csv"), "r_eq23_printed"), 0.2499, 1e-9);
}

TEST(StructureApp, BadInputsExitWithCode2AndNameTheProblem) {
  const auto d = work_dir();
  std::string err;
  EXPECT_EQ(run((d / "missing.h5").string() + " --out " + (d / "o").string(), &err), 2);
  EXPECT_NE(err.find("missing.h5"), std::string::npos) << err;

  const auto a = model(0.1, 0.2, 0.05, 1e5);
  const auto snap = d / "ok.h5";
  sphdisc::test::write_test_snapshot(snap.string(), a.s);
  {
    std::ofstream o(d / "diag_bad.csv");
    o << "time,accreted,accretion_rate\n0,0,0\n";
  }
  EXPECT_EQ(run(snap.string() + " --out " + (d / "o").string() + " --diagnostics " + (d / "diag_bad.csv").string(),
                &err),
            2);
  EXPECT_NE(err.find("diag_bad.csv: column accretion_rate_g_s"), std::string::npos) << err;
  EXPECT_EQ(run(snap.string() + " --out " + (d / "o").string() + " --diagnostics " + (d / "none.csv").string(),
                &err),
            2);
  EXPECT_NE(err.find("none.csv"), std::string::npos) << err;
  EXPECT_EQ(run(snap.string() + " --out " + (d / "o").string() + " --max-eccentricity 0", &err), 2);
  EXPECT_NE(err.find("--max-eccentricity"), std::string::npos) << err;
}
