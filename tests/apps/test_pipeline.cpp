// The main job end to end, shortened: `sphdisc pipeline` on the built-in
// default scene writes a snapshot that h5dump and h5py read, leaves a disc
// around the primary, and observes it.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "common/process.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/observe/structure.hpp"

namespace fs = std::filesystem;

namespace {
int sh(const std::string& cmd) { return test::shell(cmd).rc; }
}  // namespace

TEST(Pipeline, DefaultSceneEndToEnd) {
  const fs::path out = test::scratch_path("pipeline");
  fs::remove_all(out);
  // t = 4: the stream has circularised into a ring/disc (~600 particles).
  ASSERT_EQ(sh(std::string(SPHDISC_BINARY) + " pipeline --out " + out.string() +
               " --quiet --set time.end=4 --set time.snapshot_interval=0 --set observe.n_phases=16 > " +
               (out.string() + ".log") + " 2>&1"),
            0);
  const fs::path snap = out / "simulation" / "snapshot_000.h5";
  ASSERT_TRUE(fs::exists(snap));
  EXPECT_EQ(sh("h5dump -H " + snap.string() + " > /dev/null"), 0);
  EXPECT_EQ(sh("/usr/bin/python3 -c \"import h5py, sys; f = h5py.File(sys.argv[1]); "
               "n = f['Header'].attrs['NumPart_ThisFile'][0]; "
               "assert f['PartType0/Coordinates'].shape == (n, 3), 'shape'; "
               "assert f['PartType0/Velocities'].shape == (n, 3); "
               "assert abs(f['Units'].attrs['UnitLength_in_cm'] - 1e11) < 1; "
               "assert 'git_revision' in f['Parameters'].attrs\" " + snap.string()),
            0);
  // A disc: most particles are bound, near-circular orbits inside the primary's lobe.
  const auto s = sphdisc::observe::read_snapshot(snap.string());
  const auto pm = sphdisc::observe::measure_particles(s);
  const auto r = sphdisc::observe::measure_structure(s, pm, {});
  std::printf("t = %g: %zu particles, %zu in the disc, mean radius %.3f\n", s.time, s.size(), r.n_disc, r.r_mean);
  EXPECT_GT(s.size(), 300u);
  EXPECT_GT(r.n_disc, s.size() / 2);
  EXPECT_GT(r.r_mean, 0.05);
  EXPECT_LT(r.r_mean, 0.3);
  for (const char* f : {"line_profiles.fits", "line_profiles.csv", "trailed_spectra.fits", "doppler_map.fits",
                        "doppler_map_fbp.fits"})
    EXPECT_TRUE(fs::exists(out / "observe" / f)) << f;
  fs::remove_all(out);
}
