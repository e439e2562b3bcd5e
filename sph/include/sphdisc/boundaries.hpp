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

// Injectors on a spherical cap of radius distance_h * h about L1, inside the
// cone of the given aperture whose axis points from L1 to the primary: one on
// the axis, then rings of 6, 12, ... (the last ring possibly partial, evenly
// spaced) at polar angles up to aperture/2. In 2-D scenes they lie on the arc in
// the orbital plane. docs/physics.md explains the choice.
std::vector<Injector> make_injectors(const Scene& s, const Binary& b, double v_inj);

struct BoundaryCounts {
  std::size_t injected = 0, accreted = 0, ejected = 0;
};

}  // namespace sphdisc
