// No silent fixes: every floor or cap that changes a particle's state is
// counted over the run, written to diagnostics.csv and the snapshot Header,
// and reported; and a particle injected under global steps starts in the same
// state as under block steps (the injection state, no half kick yet).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "common/scratch.hpp"
#include "common/csv.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

using namespace sphdisc;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = test::scratch_path(name);
  fs::remove_all(d);
  return d;
}

double header_attribute(const std::string& file, const char* name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  double v = -1;
  const hid_t a = H5Aopen_by_name(f, "/Header", name, H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  if (a >= 0) {
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
  }
  H5Fclose(f);
  return v;
}

// The last diagnostics row's value in `column`.
double last_value(const fs::path& csv, const std::string& column) {
  const auto rows = test::read_csv(csv);
  EXPECT_GE(rows.size(), 2u);
  for (std::size_t k = 0; k < rows.front().size(); ++k)
    if (rows.front()[k] == column) return std::stod(rows.back().at(k));
  ADD_FAILURE() << csv << " has no column " << column;
  return -1;
}

struct FloorRun {
  RunSummary summary;
  fs::path dir;
};
FloorRun run_sod_scene(const std::string& name, std::vector<std::string> set) {
  set.push_back("time.end=0.05");
  set.push_back("time.snapshot_interval=0.05");
  const Scene s = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/sod.toml", set);
  FloorRun r{{}, fresh_dir(name)};
  RunOptions o;
  o.progress = false;
  o.checkpoint_wall_s = 0;
  r.summary = run_scene(s, r.dir.string(), o);
  return r;
}

}  // namespace

// The Sod tube as shipped (fixed h): no floor binds.
TEST(Floors, NormalSceneCountsNone) {
  const FloorRun r = run_sod_scene("normal", {});
  EXPECT_EQ(describe_clamps(r.summary.clamps), "");
  const DiagnosticsRow row{};
  for_each_diagnostics_column(row, [&](const char* column, const auto&) {
    if (std::string(column).rfind("clamp_", 0) == 0) EXPECT_EQ(last_value(r.dir / "diagnostics.csv", column), 0.0) << column;
  });
  EXPECT_EQ(header_attribute(r.summary.snapshots.back(), "ClampHMax"), 0.0);
  EXPECT_EQ(header_attribute(r.summary.snapshots.back(), "ClampEnergyFloor"), 0.0);
  fs::remove_all(r.dir);
}

// Adaptive h with h_max = 0.35 h = 1.05 dx, below the 1.2 dx that 4.8
// neighbours need at the initial density: all but the compressed particles
// are held at the cap, and the run says so everywhere.
TEST(Floors, SmoothingLengthCapIsCountedAndReported) {
  const FloorRun r = run_sod_scene("hmax", {"sph.smoothing=\"adaptive\"", "sph.h_max=0.35"});
  const auto& c = r.summary.clamps;
  // Most of the 400 particles' evaluations, one per particle per step.
  EXPECT_GT(c.h_max, 300u * r.summary.steps);
  EXPECT_LE(c.h_max, 400u * (r.summary.steps + 1));  // + the initial forces
  EXPECT_EQ(c.h_min, 0u);
  EXPECT_NE(describe_clamps(c).find("clamp_h_max = " + std::to_string(c.h_max)), std::string::npos);
  EXPECT_EQ(last_value(r.dir / "diagnostics.csv", "clamp_h_max"), static_cast<double>(c.h_max));
  EXPECT_EQ(header_attribute(r.summary.snapshots.back(), "ClampHMax"), static_cast<double>(c.h_max));
  fs::remove_all(r.dir);
}

// The default scene's stream: a particle injected during a step keeps the
// injector's velocity and thermal energy at the end of that step, under global
// and under block steps alike (its first half kick opens its next step). With
// block steps a big step of 0.002 is below every particle's limit, so each big
// step is one substep and an injection is seen where it happened.
TEST(Floors, InjectedParticlesStartAlikeUnderBothSteppings) {
  for (const char* stepping : {"global", "block"}) {
    std::vector<std::string> set = {std::string("time.stepping=\"") + stepping + "\""};
    if (std::string(stepping) == "block") set.push_back("time.max_dt=0.002");
    const Scene s = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml", set);
    Simulation sim(s);
    const double u_inj = sim.particles().internal_energy.at(0);  // injected at t = 0, before any step
    std::size_t checked = 0;
    for (int k = 0; k < 400 && checked == 0; ++k) {
      const std::uint64_t before = sim.counts().injected;
      sim.step(s.end_time);
      if (sim.counts().injected == before) continue;
      const auto& p = sim.particles();
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.id[i] < before) continue;  // ids are handed out in order
        for (const Injector& inj : sim.injectors())
          if (p.x[i] == inj.position.x() && p.y[i] == inj.position.y() && p.z[i] == inj.position.z()) {
            EXPECT_EQ(p.vx[i], inj.velocity.x()) << stepping;
            EXPECT_EQ(p.vy[i], inj.velocity.y()) << stepping;
            EXPECT_EQ(p.vz[i], inj.velocity.z()) << stepping;
            EXPECT_EQ(p.internal_energy[i], u_inj) << stepping;
            ++checked;
          }
      }
    }
    EXPECT_GT(checked, 0u) << stepping << ": no injection within 400 steps";
  }
}
