// sphdisc roche --q Q: L1, Roche-lobe radii, K1 and K2 per unit sin i.
#include <cstdio>
#include <memory>

#include "command.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/roche.hpp"
#include "sphdisc/units.hpp"

namespace {
struct Options {
  double q = 1.0;
  double m1 = 1.0;
  double separation_cm = 1e11;
};

int run(const Options& o) {
  if (!(o.q > 0)) throw sphdisc::InputError("--q: mass ratio M2/M1 must be > 0");
  sphdisc::Binary b{o.q};
  const double m2 = o.m1 * o.q;
  const auto u = sphdisc::Units::from_binary(o.m1, m2, o.separation_cm, 5.0 / 3.0);
  const double v0 = u.velocity_cms() / sphdisc::cgs::km;
  std::printf("q = M2/M1                  %.6g\n", o.q);
  std::printf("L1 (from primary, d12)     %.10f\n", b.l1());
  std::printf("R_L1 volume radius (d12)   %.6f   Eggleton 1983: %.6f\n",
              b.roche_lobe_radius_primary(), sphdisc::eggleton_radius(1.0 / o.q));
  std::printf("R_L2 volume radius (d12)   %.6f   Eggleton 1983: %.6f\n",
              b.roche_lobe_radius_secondary(), sphdisc::eggleton_radius(o.q));
  std::printf("K1 / sin i (v0)            %.6f\n", b.k1());
  std::printf("K2 / sin i (v0)            %.6f\n", b.k2());
  std::printf("for M1 = %g Msun, d12 = %g cm: v0 = %.3f km/s, P = %.4f h\n", o.m1,
              o.separation_cm, v0, u.period_s() / 3600.0);
  std::printf("K1 / sin i (km/s)          %.3f\n", b.k1() * v0);
  std::printf("K2 / sin i (km/s)          %.3f\n", b.k2() * v0);
  return 0;
}

const sphdisc::app::Register reg{{"roche", "Roche geometry of a binary: L1, lobe radii, K1, K2",
                                  [](CLI::App& sub) {
                                    auto o = std::make_shared<Options>();
                                    sub.add_option("--q", o->q, "mass ratio M2/M1")->required();
                                    sub.add_option("--m1", o->m1, "primary mass in Msun (for km/s)");
                                    sub.add_option("--separation", o->separation_cm,
                                                   "separation d12 in cm (for km/s)");
                                    return [o] { return run(*o); };
                                  }}};
}  // namespace
