// `sphdisc export --format gadget` end to end: the file read back independently
// (numpy, check_gadget_export.py) holds every field of the snapshot, and
// Debian's splash renders it, non-interactively, into a column-density map
// whose peaks and total mass are those of the particles.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/png.hpp"
#include "common/process.hpp"
#include "snapshot_fixture.hpp"
#include "sphdisc/observe/snapshot.hpp"

namespace fs = std::filesystem;
using namespace sphdisc;

namespace {
fs::path work_dir() { return ::test::scratch_root(); }

using ::test::Result;
using ::test::slurp;
// Runs `cmd` in `dir` with stdin from /dev/null (splash would otherwise wait
// for keys), stdout and stderr together.
Result shell(const std::string& cmd, const fs::path& dir = work_dir()) {
  return ::test::shell("cd '" + dir.string() + "' && OMP_NUM_THREADS=1 " + cmd + " </dev/null",
                       ::test::Streams::kMerged);
}
Result run_sphdisc(const std::string& args) { return shell(std::string(SPHDISC_BINARY) + " " + args); }

bool have_splash() { return ::test::shell("command -v splash").rc == 0; }

struct PixelMap {
  int nx = 0, ny = 0;
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
  std::vector<double> v;  // v[j * nx + i]
  // The header's min and max are the lower edges of the first and last
  // pixels: the frame is [min, min + n dx].
  double dx() const { return (xmax - xmin) / (nx - 1); }
  double dy() const { return (ymax - ymin) / (ny - 1); }
};
// A splash pixel map (-o ascii): '#' lines with the axis ranges and, last,
// "# nx ny"; then ny rows of nx values.
PixelMap read_pixel_map(const fs::path& p) {
  PixelMap m;
  std::ifstream in(p);
  std::stringstream values;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] != '#') {
      values << line << '\n';
      continue;
    }
    std::sscanf(line.c_str(), "# x axis: min = %lf max = %lf", &m.xmin, &m.xmax);
    std::sscanf(line.c_str(), "# y axis: min = %lf max = %lf", &m.ymin, &m.ymax);
    std::sscanf(line.c_str(), "# %d %d", &m.nx, &m.ny);
  }
  m.v.resize(static_cast<std::size_t>(m.nx) * m.ny);
  for (double& x : m.v) values >> x;
  if (!values) m.nx = m.ny = 0;
  return m;
}

// Distinct colours of a PNG that are not grey: the axes, labels and an empty
// frame are grey; only a rendered map adds colours (0 when it does not decode).
std::size_t coloured_shades(const fs::path& p) { return ::test::read_png(p).colours(true).size(); }

struct Blob {
  double x, y, z, m, h;
};
// Three particles whose kernels (support 2h) do not overlap, inside a frame
// that four corner particles of negligible mass fix at [0, 1] x [0, 1]
// (splash's default limits are the particles' extent).
const Blob kBlobs[] = {{0.3, 0.6, 0.2, 2e-3, 0.05}, {0.7, 0.3, -0.1, 1e-3, 0.04}, {0.6, 0.75, 0.0, 1.5e-3, 0.03}};

observe::Snapshot blob_snapshot() {
  observe::Snapshot s;
  s.time = 0.25;
  // The column density splash projects does not depend on Density (it weighs
  // rho by m / (rho h^3)); all are near 20 because splash draws a log map
  // when the density column spans several decades.
  auto add = [&](double x, double y, double z, double m, double h, double rho) {
    s.x.push_back(x), s.y.push_back(y), s.z.push_back(z);
    s.vx.push_back(0.1 * x), s.vy.push_back(-0.2 * y), s.vz.push_back(0.0);
    s.mass.push_back(m), s.smoothing_length.push_back(h);
    s.density.push_back(rho), s.internal_energy.push_back(0.01 + x);
    s.id.push_back(1000 + s.id.size());
  };
  for (const Blob& b : kBlobs) add(b.x, b.y, b.z, b.m, b.h, b.m / (b.h * b.h * b.h));
  for (double cx : {0.0, 1.0})
    for (double cy : {0.0, 1.0}) add(cx, cy, 0.0, 1e-12, 1e-3, 20.0);
  return s;
}

}  // namespace

// The default scene run to t = 2 (under a second), one snapshot at the end:
// the stream is in, a few hundred particles.
std::string simulated_snapshot() {
  static const std::string snap = [] {
    const fs::path sim = work_dir() / "sim";
    const std::string scene = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";
    const Result r = run_sphdisc("simulate " + scene + " --out " + sim.string() +
                                 " --quiet --set time.end=2 --set time.snapshot_interval=2");
    EXPECT_EQ(r.rc, 0) << r.out;
    return (sim / "snapshot_000.h5").string();
  }();
  return snap;
}

// The /Header attributes GADGET readers read, with their types and shapes (h5py).
TEST(Export, SnapshotHeaderHasWhatGadgetReadersRead) {
  const std::string snap = simulated_snapshot();
  const Result r = shell(std::string("/usr/bin/python3 ") + SPHDISC_SOURCE_DIR +
                         "/tests/observe/check_gadget_header.py " + snap);
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("OK "), std::string::npos) << r.out;
}

// A real run's snapshot: every block of the export equals the HDF5 datasets
// (floats rounded to float32, HSML = 2h, IDs exact), read by numpy.
TEST(Export, GadgetFileHoldsEveryFieldOfARealSnapshot) {
  const std::string snap = simulated_snapshot();
  ASSERT_GT(observe::read_snapshot(snap).size(), 100u);
  const fs::path out = work_dir() / "new" / "folder" / "snap.gadget";  // parents are created
  Result r = run_sphdisc("export " + snap + " --format gadget --out " + out.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  r = shell(std::string("/usr/bin/python3 ") + SPHDISC_SOURCE_DIR + "/tests/observe/check_gadget_export.py " +
            snap + " " + out.string());
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("OK "), std::string::npos) << r.out;

  if (!have_splash()) GTEST_SKIP() << "splash is not installed (apt-get install splash): not rendered";
  fs::copy_file(out, work_dir() / "real.gadget", fs::copy_options::overwrite_existing);
  r = shell("splash -f gadget real.gadget -r 9 -dev /png -o ascii");
  ASSERT_EQ(r.rc, 0) << r.out;
  // Linear or log, as splash chooses for the density range: a map that varies.
  fs::path pix;
  for (const auto& e : fs::directory_iterator(work_dir()))
    if (e.path().filename().string().find("real.gadget_") == 0 && e.path().extension() == ".pix") pix = e.path();
  const PixelMap m = read_pixel_map(pix);
  ASSERT_GT(m.nx, 100) << r.out;
  const auto [lo, hi] = std::minmax_element(m.v.begin(), m.v.end());
  EXPECT_LT(*lo, *hi) << r.out;
  EXPECT_GT(coloured_shades(work_dir() / "splash.png"), 20u) << r.out;
}

// splash -f gadget FILE -r 9 (density) -dev /png: a PNG with a rendered map,
// and (-o ascii) the column density itself. Each isolated particle's peak is
// the projected cubic spline's centre value, Sigma(0) = (3 / 2 pi) m / h^2
// (the integral of W along a line through its centre, support 2h), at the
// particle's x, y; the map integrates to the particles' mass. A wrong h
// (factor 2: Sigma(0) x 4), swapped or misread columns, or a lost mass fail.
TEST(Export, SplashRendersTheColumnDensityOfTheParticles) {
  if (!have_splash()) GTEST_SKIP() << "splash is not installed (apt-get install splash)";
  const fs::path dir = work_dir() / "blobs";
  fs::create_directories(dir);
  sphdisc::test::write_test_snapshot((dir / "blobs.h5").string(), blob_snapshot());
  Result r = run_sphdisc("export " + (dir / "blobs.h5").string() + " --format gadget --out " +
                     (dir / "blobs.gadget").string());
  ASSERT_EQ(r.rc, 0) << r.out;
  r = shell(std::string("/usr/bin/python3 ") + SPHDISC_SOURCE_DIR + "/tests/observe/check_gadget_export.py blobs.h5 blobs.gadget", dir);
  EXPECT_EQ(r.rc, 0) << r.out;

  r = shell("splash -f gadget blobs.gadget -r 9 -dev /png -o ascii", dir);
  ASSERT_EQ(r.rc, 0) << r.out;
  ASSERT_TRUE(fs::exists(dir / "splash.png")) << r.out;
  EXPECT_GT(coloured_shades(dir / "splash.png"), 20u);
  const PixelMap m = read_pixel_map(dir / "blobs.gadget_columndensity_proj.pix");
  ASSERT_GT(m.nx, 100) << r.out;
  EXPECT_NEAR(m.xmin, 0.0, 1e-6);
  EXPECT_NEAR(m.xmin + m.nx * m.dx(), 1.0, 1e-6);
  EXPECT_NEAR(m.ymin, 0.0, 1e-6);
  EXPECT_NEAR(m.ymin + m.ny * m.dy(), 1.0, 1e-6);

  double mass = 0, total = 0;
  for (double v : m.v) total += v * m.dx() * m.dy();
  for (const Blob& b : kBlobs) {
    mass += b.m;
    // The largest pixel within h of the particle: at most ~0.05 h from its
    // centre on this grid (pixel 1/534), where the projected kernel is
    // within 0.3% of its centre value.
    double best = -1;
    int bi = 0, bj = 0;
    for (int j = 0; j < m.ny; ++j)
      for (int i = 0; i < m.nx; ++i) {
        const double x = m.xmin + (i + 0.5) * m.dx(), y = m.ymin + (j + 0.5) * m.dy();
        if (std::hypot(x - b.x, y - b.y) < b.h && m.v[j * m.nx + i] > best)
          best = m.v[j * m.nx + i], bi = i, bj = j;
      }
    const double expect = 1.5 / M_PI * b.m / (b.h * b.h);
    EXPECT_NEAR(best / expect, 1.0, 0.01) << "particle at " << b.x << ", " << b.y;
    EXPECT_NEAR(m.xmin + (bi + 0.5) * m.dx(), b.x, 1.5 * m.dx());
    EXPECT_NEAR(m.ymin + (bj + 0.5) * m.dy(), b.y, 1.5 * m.dy());
  }
  // Sampled at >= 15 pixels per h, the midpoint sum of a smooth kernel is
  // within 0.1% of its integral; the corner particles add 4e-12.
  EXPECT_NEAR(total / mass, 1.0, 0.005);
}

// Bad input: one line naming the file, the dataset or the format, exit code 2,
// nothing written.
TEST(Export, BadInputIsOneClearLine) {
  const fs::path dir = work_dir() / "bad";
  fs::create_directories(dir);
  sphdisc::test::write_test_snapshot((dir / "ok.h5").string(), blob_snapshot());
  std::ofstream(dir / "text.h5") << "not a snapshot\n";
  observe::Snapshot no_density = blob_snapshot();
  no_density.density.clear();
  sphdisc::test::write_test_snapshot((dir / "no_density.h5").string(), no_density);
  const std::string out = (dir / "new" / "out.gadget").string();
  struct Case {
    std::string args, expect;
  };
  const Case cases[] = {
      {(dir / "missing.h5").string() + " --format gadget --out " + out, "missing.h5: file: does not exist"},
      {(dir / "text.h5").string() + " --format gadget --out " + out, "text.h5: file: is not an HDF5 file"},
      {(dir / "ok.h5").string() + " --format vtk --out " + out, "--format vtk: unknown export format (expected: gadget)"},
      {(dir / "no_density.h5").string() + " --format gadget --out " + out,
       "no_density.h5: /PartType0/Density: missing (the GADGET format needs it for the RHO block)"},
  };
  for (const Case& c : cases) {
    const Result r = run_sphdisc("export " + c.args);
    EXPECT_EQ(r.rc, 2) << c.args << "\n" << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "new")) << c.args;  // not even its folder
  }
}
