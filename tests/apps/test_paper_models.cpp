// The paper's two models, shortened (h = 0.01, the paper's accretion radius
// 0.02, t = 8 instead of 22): at equal times the physically viscous disc
// (alpha_ss = 1) is larger and accretes faster than the inviscid one
// (Lanzafame 2003, Sect. 4.2), and the structure measurements report it.
#include <gtest/gtest.h>

#include <filesystem>

#include "common/scratch.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/observe/structure.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/scene.hpp"

using namespace sphdisc;

namespace {
struct Model {
  observe::StructureResult structure;
  double accreted = 0;
};

Model run_model(const std::string& name) {
  const std::string dir = test::scratch_path("paper-" + name).string();
  std::filesystem::remove_all(dir);
  const Scene s = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/lanzafame2003-" + name + ".toml",
                             {"sph.h=0.01", "boundaries.accretion_radius_h=2", "time.end=8",
                              "time.snapshots=[]", "time.checkpoint_wall_s=0"});
  RunOptions ro;
  ro.progress = false;
  const RunSummary run = run_scene(s, dir, ro);
  const observe::Snapshot snap = observe::read_snapshot(run.snapshots.back());
  observe::StructureOptions o;
  o.alpha_ss = s.alpha_ss;
  const auto pm = observe::measure_particles(snap, o);
  Model m;
  m.structure = observe::measure_structure(snap, pm, o);
  m.accreted = static_cast<double>(observe::read_diagnostics(run.diagnostics).accreted.back());
  std::filesystem::remove_all(dir);
  return m;
}
}  // namespace

TEST(PaperModels, ViscousDiscIsLargerAndAccretesFaster) {
  const Model inviscid = run_model("inviscid"), viscous = run_model("viscous");
  std::printf("t = 8, h = 0.01: mean disc radius inviscid %.4f viscous %.4f; accreted %g vs %g; "
              "disc particles %zu vs %zu; opening angle %.1f vs %.1f deg\n",
              inviscid.structure.r_mean, viscous.structure.r_mean, inviscid.accreted, viscous.accreted,
              inviscid.structure.n_disc, viscous.structure.n_disc, inviscid.structure.opening_angle_deg,
              viscous.structure.opening_angle_deg);
  // Measured: r_mean 0.127 vs 0.148 (+17%), accreted 259 vs 356 (1.37x); the
  // same runs to t = 12 gave 0.142 vs 0.162 and 555 vs 697 (1.26x). Require the
  // direction with margins of about a third of the measured differences.
  EXPECT_GT(viscous.structure.r_mean, 1.05 * inviscid.structure.r_mean);
  EXPECT_GT(viscous.accreted, 1.1 * inviscid.accreted);
  EXPECT_GT(inviscid.structure.n_disc, 100u);
  EXPECT_GT(viscous.structure.n_disc, 100u);
}
