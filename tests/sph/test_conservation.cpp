// Conservation laws: total linear momentum to round-off without external
// forces (pair terms are exactly antisymmetric), and total energy in an
// adiabatic test (leapfrog error only).
#include <gtest/gtest.h>

#include <algorithm>

#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

using namespace sphdisc;

namespace {
// A periodic 3-D box with a random velocity field (supersonic in places, so the
// artificial viscosity is active).
Scene box(const std::string& extra = "") {
  return parse_scene(R"(
[gas]
gamma = 1.4
[sph]
h = 0.08
dimensions = 3
[physics]
frame = "none"
[boundaries]
periodic = [true, true, true]
box_min = [0, 0, 0]
box_max = [1, 1, 1]
[initial]
setup = "lattice"
spacing = 0.0667
density = 1.0
pressure = 1.0
amplitude = 1.5
seed = 7
[time]
courant = 0.2
)" + extra, "box");
}
}  // namespace

TEST(Conservation, MomentumToRoundOff) {
  Simulation sim(box());
  const Vec3 P0 = sim.total_momentum();
  double scale = 0;  // sum |m v|: the natural size of round-off in the total
  for (std::size_t i = 0; i < sim.particles().size(); ++i)
    scale += sim.particles().mass[i] * std::abs(sim.particles().vx[i]);
  sim.advance_to(0.1);
  const Vec3 P1 = sim.total_momentum();
  std::printf("momentum drift %.3e (scale %.3e, %zu steps)\n", (P1 - P0).norm(), scale, sim.steps());
  // Each step adds round-off ~1e-16 * scale per pair sum; 1e-12 relative to the
  // scale allows ~1e4 steps of accumulation and would catch any asymmetric term.
  EXPECT_LT((P1 - P0).norm(), 1e-12 * scale);
}

TEST(Conservation, TotalEnergyInAdiabaticFlow) {
  Simulation sim(box());
  const double E0 = sim.energies().total();
  sim.advance_to(0.1);
  const double E1 = sim.energies().total();
  std::printf("energy drift %.3e relative (%zu steps)\n", std::abs(E1 - E0) / E0, sim.steps());
  // The spatial discretisation conserves sum m (eps + v^2/2) exactly; what is
  // left is the leapfrog's O(dt^2) error with courant = 0.2, measured at
  // ~5e-4 here; 2e-3 leaves margin while catching any non-conservative term
  // (the Eq. 8 / Eq. 9 mix-ups we tried show up at the percent level).
  EXPECT_LT(std::abs(E1 - E0) / E0, 2e-3);
}

TEST(Conservation, EnergyErrorFallsWithTimeStep) {
  // Second order: halving the Courant number cuts the energy error by ~4.
  Scene sb = box("");
  sb.courant = 0.05;
  Scene sa = box("");
  sa.courant = 0.2;
  Simulation A(sa), B(sb);
  const double E0 = A.energies().total();
  A.advance_to(0.05);
  B.advance_to(0.05);
  const double ea = std::abs(A.energies().total() - E0), eb = std::abs(B.energies().total() - E0);
  std::printf("energy error courant 0.2: %.3e, 0.05: %.3e\n", ea / E0, eb / E0);
  EXPECT_LT(eb, ea / 4.0);
}

// Variable h with the grad-h terms: the pair terms stay
// antisymmetric (momentum to round-off), and with the Omega terms the
// discretisation conserves energy as well, so only the leapfrog error and the
// tolerance of the h iteration (1e-4 relative in h) remain.
namespace {
Scene adaptive_box(double h_tolerance = 1e-4) {
  Scene s = box();
  s.adaptive_h = true;
  s.h_tolerance = h_tolerance;
  return s;
}
}  // namespace

TEST(ConservationAdaptiveH, MomentumToRoundOff) {
  Simulation sim(adaptive_box());
  const Vec3 P0 = sim.total_momentum();
  double scale = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i)
    scale += sim.particles().mass[i] * std::abs(sim.particles().vx[i]);
  sim.advance_to(0.1);
  const Vec3 P1 = sim.total_momentum();
  const auto& h = sim.particles().smoothing_length;
  std::printf("adaptive h: momentum drift %.3e (scale %.3e, %zu steps), h in [%.4f, %.4f]\n",
              (P1 - P0).norm(), scale, sim.steps(), *std::min_element(h.begin(), h.end()),
              *std::max_element(h.begin(), h.end()));
  // h must actually vary for this to test the variable-h pair terms.
  EXPECT_GT(*std::max_element(h.begin(), h.end()), 1.1 * *std::min_element(h.begin(), h.end()));
  EXPECT_LT((P1 - P0).norm(), 1e-12 * scale);
}

TEST(ConservationAdaptiveH, TotalEnergyInAdiabaticFlow) {
  Simulation sim(adaptive_box(1e-8));
  const double E0 = sim.energies().total();
  sim.advance_to(0.1);
  const double E1 = sim.energies().total();
  std::printf("adaptive h: energy drift %.3e relative (%zu steps)\n", std::abs(E1 - E0) / E0, sim.steps());
  // Same bound as with fixed h: the grad-h terms make the scheme conservative.
  EXPECT_LT(std::abs(E1 - E0) / E0, 2e-3);
}
