// Boundaries (paper Sect. 3): injectors fill at the rate their geometry
// implies; particles inside the accretion radius and beyond the outer radius
// are removed and counted.
#include <gtest/gtest.h>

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
