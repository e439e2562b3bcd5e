// The real case: U Gem's 28 H-alpha spectra (Echevarria et al. 2007, data/observed/ugem99) read
// from their ASCII list, reconstructed by FBP and MEM, and set against the literature picture of
// the quiescent disc: a ring about the white dwarf at (0, -K1), emission at the secondary and a
// bright spot in the upper-left quadrant (Marsh et al. 1990; Unda-Sanzana et al. 2006).
// Small maps (40 pixels of 60 km/s) keep the run to a few seconds.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/fits_check.hpp"
#include "common/process.hpp"
#include "sphdisc/observe/compare.hpp"
#include "sphdisc/observe/mem.hpp"
#include "sphdisc/observe/observed.hpp"
#include "sphdisc/observe/observed_tomogram.hpp"
#include "sphdisc/observe/tomography.hpp"

namespace fs = std::filesystem;
using namespace sphdisc::observe;

namespace {
const std::string kList = std::string(SPHDISC_SOURCE_DIR) + "/data/observed/ugem99/ugem0all.fas";
constexpr double kGamma = 36.0, kK1 = 107.0, kQ = 0.35;
const double kK2 = kK1 / kQ;  // 306 km/s

ObservedTomogramOptions ugem_options() {
  ObservedTomogramOptions o;
  o.observed.rest_wavelength_A = 6562.8;
  o.observed.v_max_kms = 1200;
  o.gamma_kms = kGamma;
  o.q = kQ;
  o.k1_kms = kK1;
  o.inclination_deg = 70;
  return o;
}

// Azimuthal mean of a map about (0, -K1) in rings of one pixel: the radius where it peaks.
double ring_radius(const DopplerMap& m) {
  const MapGrid& g = m.grid;
  const int nb = static_cast<int>(g.v_max_kms / g.pixel_kms());
  std::vector<double> sum(nb, 0.0), cnt(nb, 0.0);
  for (int iy = 0; iy < g.n; ++iy)
    for (int ix = 0; ix < g.n; ++ix) {
      const int b = static_cast<int>(std::hypot(g.centre(ix), g.centre(iy) + kK1) / g.pixel_kms());
      if (b < nb) sum[b] += m.at(ix, iy), cnt[b] += 1;
    }
  int best = 1;
  for (int b = 1; b < nb; ++b)
    if (sum[b] / cnt[b] > sum[best] / cnt[best]) best = b;
  return (best + 0.5) * g.pixel_kms();
}

// Mean map value within `r` km/s of (vx, vy), over the map's mean on the ring annulus.
double mean_near(const DopplerMap& m, double vx, double vy, double r) {
  double s = 0, n = 0;
  for (int iy = 0; iy < m.grid.n; ++iy)
    for (int ix = 0; ix < m.grid.n; ++ix)
      if (std::hypot(m.grid.centre(ix) - vx, m.grid.centre(iy) - vy) < r) s += m.at(ix, iy), n += 1;
  return s / n;
}

using test::Result;
Result shell(const std::string& cmd) { return test::shell(cmd, test::Streams::kMerged); }
}  // namespace

// The list reads: 28 spectra in time order (two wraps through phase 0), exposure widths 0.0393,
// a noise of 0.2-0.5 continuum units per 6.7 km/s pixel, and the double-peaked H-alpha profile of
// a high-inclination disc: phase-averaged peaks at about -/+ 500 km/s about gamma. The peaks are
// placed within 350-650 km/s of gamma: v_K sin i at the outer disc (R ~ 0.3-0.4 a) is 560-650 km/s
// and the emission-weighted peak sits inside it.
TEST(UGem, Ingests) {
  const auto s = read_observed(kList, ugem_options().observed);
  ASSERT_EQ(s.n_phases(), 28u);
  EXPECT_DOUBLE_EQ(s.phase.front(), 0.7150);
  EXPECT_DOUBLE_EQ(s.phase.back(), 0.1372);
  for (std::size_t k = 0; k < 28; ++k) {
    EXPECT_DOUBLE_EQ(s.phase_width[k], 0.0393);
    EXPECT_GT(s.sigma[k], 0.15);
    EXPECT_LT(s.sigma[k], 0.6);
  }
  EXPECT_NEAR(s.dv_kms(), 6.709, 0.01);
  std::vector<double> mean(s.n_velocities(), 0.0);
  for (std::size_t k = 0; k < 28; ++k)
    for (std::size_t j = 0; j < s.n_velocities(); ++j) mean[j] += s.at(k, j) / 28;
  double vb = 0, vr = 0, fb = -1, fr = -1;
  for (std::size_t j = 0; j < s.n_velocities(); ++j) {
    const double v = s.velocity_kms[j] - kGamma;
    if (v < 0 && mean[j] > fb) fb = mean[j], vb = v;
    if (v > 0 && mean[j] > fr) fr = mean[j], vr = v;
  }
  std::printf("U Gem mean profile peaks at %.0f and %.0f km/s about gamma\n", vb, vr);
  EXPECT_LT(vb, -350);
  EXPECT_GT(vb, -650);
  EXPECT_GT(vr, 350);
  EXPECT_LT(vr, 650);
}

// FBP and MEM of the 28 spectra: both show the ring about (0, -K1) at the same radius, 550-700
// km/s (at the full resolution of docs/observed-data.md: 612 km/s FBP, 648 km/s MEM; v_K sin i at
// the disc edge, R ~ 0.35 a, is ~610 km/s), and compact emission at the secondary: the map
// within 100 km/s of (0, +K2) is brighter than the ring's mean by more than 1.3 (measured 1.44
// FBP, 1.70 MEM here), and the brightest pixel there lies inside the secondary's Roche lobe (at
// full resolution it sits on the inner face, Vy = 216-252 km/s; 60 km/s pixels cannot say that). MEM reaches
// chi^2/N = 2.1 (the floor at 60 km/s bins is ~2.0: line variability and flickering that no fixed
// map fits; uniform default here) and correlates with FBP at r > 0.7 (measured 0.91).
TEST(UGem, FbpAndMemShowRingAndSecondary) {
  ObservedTomogramOptions o = ugem_options();
  const MapGrid grid{40, 1200.0};
  const TomogramData d = load_tomogram_data(kList, o, grid.pixel_kms());
  EXPECT_NEAR(d.spectra.velocity.dv_kms, 60.0, 1e-9);
  const DopplerMap fbp = filtered_back_projection(d.spectra, grid);
  MemOptions mo;
  mo.target_chi2_reduced = 2.1;
  mo.default_map = MemDefault::kUniform;  // the floating default runs in the command test below
  const MemResult mem = mem_reconstruct(d.spectra, d.sigma, d.phase_width, grid, mo);
  EXPECT_TRUE(mem.converged) << mem.report;
  const double rf = ring_radius(fbp), rm = ring_radius(mem.map);
  std::printf("ring radius FBP %.0f MEM %.0f km/s; MEM chi2/N %.3f in %d alpha steps, %d BFGS\n",
              rf, rm, mem.chi2_reduced, mem.alpha_steps, mem.bfgs_iterations);
  for (const DopplerMap* m : {&fbp, &mem.map}) {
    const double r = ring_radius(*m);
    EXPECT_GT(r, 550);
    EXPECT_LT(r, 700);
    double ring = 0, n = 0, best = -1, bx = 0, by = 0;
    for (int iy = 0; iy < grid.n; ++iy)
      for (int ix = 0; ix < grid.n; ++ix) {
        const double vx = grid.centre(ix), vy = grid.centre(iy);
        const double R = std::hypot(vx, vy + kK1);
        if (std::abs(R - r) < 150 && std::hypot(vx, vy - kK2) > 150) ring += m->at(ix, iy), n += 1;
        if (std::hypot(vx, vy - kK2) < 100 && m->at(ix, iy) > best) best = m->at(ix, iy), bx = vx, by = vy;
      }
    ring /= n;
    const double secondary = mean_near(*m, 0, kK2, 100);
    std::printf("  secondary / ring %.2f, brightest at (%.0f, %.0f)\n", secondary / ring, bx, by);
    EXPECT_GT(secondary, 1.3 * ring);
    // Inside the secondary's Roche lobe in velocity: K2 +- R_L2 v0 sin i ~ 306 +- 120 km/s.
    EXPECT_LT(std::abs(bx), 130);
    EXPECT_GT(by, 180);
    EXPECT_LT(by, 430);
  }
  EXPECT_NEAR(rf, rm, 1.01 * grid.pixel_kms());
  const double c = pearson_correlation(fbp.image, mem.map.image);
  std::printf("FBP vs MEM r = %.3f\n", c);
  EXPECT_GT(c, 0.7);
}

// `sphdisc tomogram LIST --method mem` on the real set, then `sphdisc compare` of the spectra the
// map predicts against the data: every FITS passes fitsverify and astropy, the fit of the
// predicted spectra to the data correlates at r > 0.9, and the fitted systemic velocity is that
// of the map (36 km/s) within 5 km/s.
TEST(UGem, TomogramAndCompareCommands) {
  const fs::path dir = test::scratch("ugem");
  const std::string bin = SPHDISC_BINARY;
  const std::string map = (dir / "ugem_mem.fits").string();
  Result r = shell(bin + " tomogram " + kList + " --method mem --rest-wavelength 6562.8 --gamma 36" +
                       " --q 0.35 --k1 107 --inclination 70 --pixels 32 --target-chi2 2.6 --out " + map);
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("MEM converged"), std::string::npos) << r.out;
  const std::string pred = (dir / "ugem_mem_predicted.fits").string();
  const std::string data = (dir / "ugem_mem_data.fits").string();
  for (const auto& f : {map, pred, data, (dir / "ugem_mem.png").string(), (dir / "ugem_mem.json").string()})
    EXPECT_TRUE(fs::exists(f)) << f;
  const fs::path cmp = dir / "cmp";
  r = shell(bin + " compare " + pred + " " + kList + " --rest-wavelength 6562.8 --dv 75 --out " +
                cmp.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  const auto pc = r.out.find("\"correlation\": ");
  ASSERT_NE(pc, std::string::npos) << r.out;
  EXPECT_GT(std::stod(r.out.substr(pc + 15)), 0.9) << r.out;
  const auto pg = r.out.find("\"gamma_kms\": ");
  ASSERT_NE(pg, std::string::npos);
  EXPECT_NEAR(std::stod(r.out.substr(pg + 13)), 36.0, 5.0) << r.out;
  for (const auto& f : {map, pred, data, (cmp / "residual.fits").string()}) test::expect_valid_fits(f);
  // The JSON summaries parse, and MEM's says it converged on its target.
  for (const auto& j : {(dir / "ugem_mem.json").string(), (cmp / "compare.json").string()}) {
    const Result p = shell("/usr/bin/python3 -c \"import json,sys; d=json.load(open(sys.argv[1])); "
                           "print(d.get('mem', {}).get('converged'), d['chi2_reduced'])\" " + j);
    EXPECT_EQ(p.rc, 0) << j << "\n" << p.out;
    if (j.find("ugem_mem.json") != std::string::npos) EXPECT_EQ(p.out.rfind("True", 0), 0u) << p.out;
  }
  // The bad-input path through the command: no rest wavelength for an ASCII set is one clear
  // error with exit code 2 and no map written.
  const std::string none = (dir / "none.fits").string();
  r = shell(bin + " tomogram " + kList + " --method fbp --out " + none);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("no rest wavelength"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(none));
}
