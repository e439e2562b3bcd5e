#pragma once
// Boundaries of the paper (Sect. 3): L1 injectors at the outer edge, accretion
// inside accretion_radius of the primary, ejection beyond outer_radius.
#include <cstddef>
#include <vector>

#include "sphdisc/roche.hpp"
#include "sphdisc/scene.hpp"

namespace sphdisc {

struct Injector {
  Vec3 position;  // co-rotating frame
  Vec3 velocity;  // v_inj, directed radially away from L1
};

// Lattice spacing of the nozzle, units of h: just over h, so that a particle
// new at one injector never blocks its neighbour under the "no particle within
// h" rule.
inline constexpr double kNozzleSpacing = 1.01;

// The L1 injectors of the scene's [injection] layout, each with its velocity
// v_inj directed radially away from L1, inside the cone of the given aperture
// whose axis points from L1 to the primary (docs/physics.md explains both):
// - paper: `injectors` points on the spherical cap of radius distance_h x h
//   about L1, one on the axis, then rings of 6, 12, ... (the last ring possibly
//   partial, evenly spaced) at polar angles up to aperture/2;
// - nozzle: a lattice of spacing kNozzleSpacing x h (hexagonal; a line in 2-D)
//   filling the disc of nozzle_radius across the axis, on the sphere of radius
//   nozzle_distance() about L1 (the cap the cone cuts with that radius).
// In 2-D scenes they lie in the orbital plane.
std::vector<Injector> make_injectors(const Scene& s, const Binary& b, double v_inj);

// Mass of a particle the injectors release: [sph] particle_mass if given;
// for the nozzle rho_inj A h / n (A its cross-section: pi R^2, or 2R in 2-D),
// so that the mass flux rho_inj A v_inj does not depend on h; else h^d.
double injected_particle_mass(const Scene& s, std::size_t n_injectors);

struct BoundaryCounts {
  std::size_t injected = 0, accreted = 0, ejected = 0;
};

}  // namespace sphdisc
