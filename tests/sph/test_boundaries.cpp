// Boundaries (paper Sect. 3): injectors fill at the rate their geometry
// implies; particles inside the accretion radius and beyond the outer radius
// are removed and counted.
#include <gtest/gtest.h>

#include <cmath>

#include "sphdisc/boundaries.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

using namespace sphdisc;

TEST(Boundaries, InjectorFillRateMatchesGeometry) {
  // One injector, no pressure or gravity to disturb the stream: a particle is
  // created whenever the previous one has moved h away, i.e. at the rate
  // v_inj / h, up to the step granularity (a new particle appears on the first
  // step after the gap reaches h).
  Scene s = parse_scene(R"(
[injection]
injectors = 1
velocity_kms = 130
[sph]
h = 0.01
[physics]
artificial_viscosity = false
[time]
max_dt = 0.001
)", "inject");
  Simulation sim(s);
  // Freeze the field: the test is about the injector, not the dynamics.
  const double v_inj = s.injection_velocity_kms * 1e5 / sim.units().velocity_cms();
  sim.advance_to(0.4);
  const double expected = 1 + 0.4 * v_inj / s.h;
  const double got = static_cast<double>(sim.counts().injected);
  std::printf("injected %g, geometry implies %g\n", got, expected);
  // The stream accelerates slightly away from L1 (gravity and Coriolis), which
  // can only open gaps sooner; with dt = 1e-3 each creation is late by at most
  // one step (dt v_inj / h = 2.5% of an interval).
  EXPECT_NEAR(got, expected, 0.06 * expected);
  EXPECT_EQ(sim.counts().accreted + sim.counts().ejected, 0u);
}

TEST(Boundaries, AccretionAndEjectionRemoveAndCount) {
  Scene s = parse_scene(R"(
[injection]
enabled = false
[initial]
setup = "lattice"
[sph]
h = 0.005
[boundaries]
accretion_radius_h = 4
outer_radius = 0.6
)", "boundaries");
  Particles p;
  auto add = [&](double x, double vx) {
    const std::size_t i = p.append();
    p.x[i] = x;
    p.vx[i] = vx;
    p.mass[i] = 1e-9;
    p.internal_energy[i] = 1e-6;
    p.id[i] = i;
  };
  add(0.021, -1.0);  // falls inside 4h = 0.02 at once
  add(0.3, 0.0);     // stays
  add(0.599, 5.0);   // leaves the sphere of radius 0.6
  add(-0.4, 0.0);    // stays (for a while)
  Simulation sim(s, p);
  sim.advance_to(0.01);
  EXPECT_EQ(sim.counts().accreted, 1u);
  EXPECT_EQ(sim.counts().ejected, 1u);
  EXPECT_EQ(sim.particles().size(), 2u);
  std::vector<std::uint64_t> ids(sim.particles().id.begin(), sim.particles().id.end());
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<std::uint64_t>{1, 3}));
}

namespace {
Scene nozzle_scene(double h, double max_dt) {
  Scene s = parse_scene("[injection]\nlayout = \"nozzle\"\n[sph]\nh = " + std::to_string(h) +
                            "\n[boundaries]\naccretion_radius_h = 2\n",
                        "nozzle");
  s.max_dt = max_dt;
  return s;
}
}  // namespace

TEST(Boundaries, NozzleLatticeKeepsItsWidthAndGrowsFourfoldPerHalving) {
  // The nozzle's injectors fill the disc of radius R across the axis, all on
  // the sphere of radius D about L1, inside the 57 deg cone, never closer than
  // h to each other (else one's new particle would block the next).
  std::size_t n_prev = 0;
  for (double h : {0.005, 0.0025, 0.00125, 0.000625}) {
    const Scene s = nozzle_scene(h, 0.05);
    const Binary b{s.q()};
    const auto inj = make_injectors(s, b, 1.0);
    const Vec3 l1(b.l1(), 0, 0);
    double sum_r2 = 0, min_gap = 1e9;
    for (std::size_t i = 0; i < inj.size(); ++i) {
      const Vec3 d = inj[i].position - l1;
      EXPECT_NEAR(d.norm(), s.nozzle_distance(), 1e-12);
      EXPECT_LE(std::acos(-d.x() / d.norm()), 0.5 * s.injector_aperture_deg * M_PI / 180 + 1e-12);
      EXPECT_NEAR(inj[i].velocity.dot(d) / d.norm(), 1.0, 1e-12);  // radial from L1, speed v_inj
      sum_r2 += d.y() * d.y() + d.z() * d.z();
      for (std::size_t j = 0; j < i; ++j) min_gap = std::min(min_gap, (inj[j].position - inj[i].position).norm());
    }
    if (inj.size() > 1) EXPECT_GT(min_gap, h);
    // Width: the RMS distance of the (equal-mass) injectors from the axis
    // against R / sqrt(2), that of the uniformly filled disc. A lattice cut at
    // R has an effective rim anywhere within half a spacing a of R, and
    // d(rms)/rms = dR/R, so |rms / (R/sqrt 2) - 1| <= a / (2R).
    const double rms = std::sqrt(sum_r2 / inj.size()), a = kNozzleSpacing * h;
    const double cont = s.nozzle_radius / std::sqrt(2.0);
    std::printf("h = %.6f: %zu injectors, width (RMS from axis) %.5f, disc %.5f, bound %.1f%%\n", h,
                inj.size(), rms, cont, 100 * a / (2 * s.nozzle_radius));
    EXPECT_NEAR(rms / cont, 1.0, a / (2 * s.nozzle_radius)) << "h = " << h;
    // Number: area / (sqrt(3)/2 a^2) lattice cells, up to the rim's 2 pi R / a.
    const double cells = M_PI * s.nozzle_radius * s.nozzle_radius / (0.5 * std::sqrt(3.0) * a * a);
    EXPECT_NEAR(static_cast<double>(inj.size()), cells, 2 * M_PI * s.nozzle_radius / a) << "h = " << h;
    if (n_prev > 0) {
      EXPECT_GT(inj.size(), 3 * n_prev);
      EXPECT_LT(inj.size(), 5 * n_prev);
    }
    n_prev = inj.size();
  }
}

TEST(Boundaries, NozzleMassFluxDoesNotDependOnH) {
  // The default scene's physics (pressure, artificial viscosity, the Roche
  // field), global steps no longer than 1/20 of the injection interval h/v_inj
  // (the step granularity then delays each new particle by at most 5%, alike
  // at every h). The mass flux is measured between the first and the last
  // injection events, so the whole number of particles per event does not
  // quantise it. Expected: rho_inj pi R^2 v_inj (code units), at every h.
  struct Run { double flux; std::size_t injectors, injected; };
  auto run = [](double h) {
    Scene probe = nozzle_scene(h, 1);
    Simulation sim0(probe);
    const double v_inj = probe.injection_velocity_kms * 1e5 / sim0.units().velocity_cms();
    Simulation sim(nozzle_scene(h, 0.05 * h / v_inj));
    const double t_end = 20 * h / v_inj * 1.0001;  // 20 injection intervals
    double t_first = -1, t_last = 0;
    std::size_t n_first = 0, n_last = 0, n_prev = sim.counts().injected;
    while (sim.time() < t_end) {
      sim.step(t_end);
      const std::size_t n = sim.counts().injected;
      if (n != n_prev) {
        if (t_first < 0) t_first = sim.time(), n_first = n;
        t_last = sim.time(), n_last = n;
      }
      n_prev = n;
    }
    const double flux = sim.particle_mass() * static_cast<double>(n_last - n_first) / (t_last - t_first);
    const double expected = probe.injection_density * M_PI * probe.nozzle_radius * probe.nozzle_radius * v_inj;
    std::printf("h = %.4f: %zu injectors, %zu injected to t = %.3f, mass flux %.5e (rho pi R^2 v_inj %.5e)\n", h,
                sim.injectors().size(), sim.counts().injected, t_end, flux, expected);
    // Absolute: late by at most one step (5% of an interval), early where the
    // Roche field and pressure speed the previous particle away.
    EXPECT_NEAR(flux / expected, 1.0, 0.06) << "h = " << h;
    return Run{flux, sim.injectors().size(), static_cast<std::size_t>(sim.counts().injected)};
  };
  const Run coarse = run(0.01), mid = run(0.005), fine = run(0.0025);
  // Halving h: the flux within 5%, the particles injected per unit time ~8x
  // (4x the injectors, each twice as often; rim effects of the few-point
  // lattices at the coarse end).
  EXPECT_NEAR(mid.flux / coarse.flux, 1.0, 0.05);
  EXPECT_NEAR(fine.flux / mid.flux, 1.0, 0.05);
  EXPECT_EQ(coarse.injectors, 1u);  // h = 0.01 exceeds the nozzle's radius: one injector
  // Both runs span 20 intervals, the finer one half the time.
  EXPECT_NEAR(2.0 * static_cast<double>(fine.injected) / static_cast<double>(mid.injected), 8.0, 2.0);
}
