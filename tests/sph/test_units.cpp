// Units: the checkable numbers of docs/conventions.md "Units" (paper Sect. 3).
#include <gtest/gtest.h>

#include "sphdisc/units.hpp"

using namespace sphdisc;

TEST(Units, PaperSystemNumbers) {
  const auto u = Units::from_binary(1.0, 1.0, 1e11, 1.01);
  // docs/conventions.md quotes 5 significant figures; constants (G, Msun) differ between
  // sources at the 1e-4 level, so compare to 2e-4 relative.
  EXPECT_NEAR(u.velocity_cms() / 1e5, 515.26, 515.26 * 2e-4);
  EXPECT_NEAR(u.period_s() / 3600.0, 3.387, 3.387 * 2e-4);
  EXPECT_NEAR(u.temperature_K(), 3.216e5, 3.216e5 * 5e-4);
  const double eps = u.internal_energy_from_temperature(1e4);
  const double cs = u.sound_speed(eps);
  EXPECT_NEAR(cs * u.velocity_cms() / 1e5, 9.13, 9.13 * 1e-3);
  EXPECT_NEAR(cs, 0.01772, 0.01772 * 1e-3);
  const double vinj = 130e5 / u.velocity_cms();
  EXPECT_NEAR(vinj, 0.2523, 0.2523 * 1e-3);
  EXPECT_NEAR(vinj / cs, 14.2, 0.05);
}

TEST(Units, SeparationFromPeriodInvertsKepler) {
  const auto u = Units::from_binary(1.0, 1.0, 1e11, 5.0 / 3.0);
  EXPECT_NEAR(Units::separation_from_period(1.0, 1.0, u.period_s()), 1e11, 1e11 * 1e-12);
}
