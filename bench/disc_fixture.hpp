#pragma once
// A representative disc-like particle distribution for the SPH benchmarks: a
// Keplerian disc about the primary of the paper's binary (q = 1), 0.03 < r_xy <
// 0.30, flared with half thickness 0.05 r_xy, at 1e4 K, positions drawn
// uniformly in its volume. h is chosen from N so that every N has the same mean
// neighbour count (the cost per particle-update is then comparable across N):
// the mean spacing is (V / N)^(1/3) and h = 1.2 spacing, about 58 neighbours
// within 2h, close to what the default scene's disc has.
#include <cmath>
#include <cstddef>
#include <random>

#include "sphdisc/neighbours.hpp"
#include "sphdisc/particles.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc::bench {

inline constexpr double kRin = 0.03, kRout = 0.30, kFlare = 0.05;

// Volume of the flared disc: integral of 2 pi r (2 kFlare r) dr.
inline double disc_volume() {
  return 2.0 * M_PI * 2.0 * kFlare * (kRout * kRout * kRout - kRin * kRin * kRin) / 3.0;
}
inline double disc_h(std::size_t n) { return 1.2 * std::cbrt(disc_volume() / static_cast<double>(n)); }

// The default scene's physics at smoothing length h (no injection: the disc is
// given), binary frame.
inline Scene disc_scene(double h) {
  Scene s;
  s.source = "bench disc";
  s.h = h;
  s.injection = false;
  s.setup = InitialSetup::kLattice;  // only a label: the particles are passed in
  s.accretion_radius_h = 0.5 * kRin / h;
  s.outer_radius = 0.6;
  s.checkpoint_wall_s = 0;
  return s;
}

// N particles in cell order (as a run keeps them, reordered every few steps).
inline Particles disc_particles(std::size_t n, const Scene& s) {
  const Units u = Units::from_binary(s.m1_msun, s.m2_msun, s.separation_cm, s.gamma,
                                     s.mean_molecular_weight);
  const double m1 = 1.0 / (1.0 + s.q());
  const double eps = u.internal_energy_from_temperature(1e4);
  Particles p;
  p.resize(n);
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double a3 = kRin * kRin * kRin, b3 = kRout * kRout * kRout;
  for (std::size_t i = 0; i < n; ++i) {
    // Density of points in r: proportional to r * (2 kFlare r) = r^2.
    const double r = std::cbrt(a3 + (b3 - a3) * uni(rng));
    const double phi = 2.0 * M_PI * uni(rng);
    const double z = kFlare * r * (2.0 * uni(rng) - 1.0);
    const double c = std::cos(phi), sn = std::sin(phi);
    // Keplerian about the primary, seen in the frame rotating with Omega = 1
    // about the primary's axis: v_rot = (v_K - r) phi-hat.
    const double vphi = std::sqrt(m1 / r) - r;
    p.x[i] = r * c;
    p.y[i] = r * sn;
    p.z[i] = z;
    p.vx[i] = -vphi * sn;
    p.vy[i] = vphi * c;
    p.vz[i] = 0;
    p.vhx[i] = p.vx[i];
    p.vhy[i] = p.vy[i];
    p.vhz[i] = p.vz[i];
    p.mass[i] = std::pow(s.h, 3);
    p.internal_energy[i] = eps;
    p.u_half[i] = eps;
    p.smoothing_length[i] = s.h;
    p.id[i] = i;
  }
  NeighbourGrid g;
  g.build(p, 2.0 * s.h, Domain{});
  p.permute(g.cell_order());
  return p;
}

}  // namespace sphdisc::bench
