#pragma once
// Curves drawn over Doppler tomograms, in the map's velocity coordinates
// (Vx, Vy) = (v_in,x, v_in,y) sin i, km/s (docs/conventions.md): the secondary's Roche
// lobe, the ballistic stream from L1, the Keplerian disc velocity along the
// stream's path, and the two stars.
#include <string>
#include <vector>

#include "sphdisc/roche.hpp"

namespace sphdisc::observe {

struct OverlayCurve {
  std::string name;           // roche_lobe_secondary, stream_ballistic, stream_keplerian, primary, secondary
  std::vector<double> vx, vy; // km/s, projected (times sin i)
  std::vector<double> x, y;   // position in the co-rotating frame, d12 (origin primary)
};

struct OverlayOptions {
  double stream_v_start = 0.0;  // speed at L1, code units (0: the Lubow & Shu stream)
  double stream_r_min = 0.05;   // stop the stream this close to the primary (d12)
  int lobe_points = 361;
};

// Distance from the secondary's centre along `direction` (any 3-D vector) to the critical
// equipotential Phi_eff = phi_crit (Phi_eff at L1 for the Roche lobe), units of d12.
double secondary_lobe_radius(const Binary& b, const Vec3& direction, double phi_crit);

// The stream is followed from L1 until its first pericentre or r_min; the lobe
// is the section of the critical equipotential through L1 by the orbital plane.
std::vector<OverlayCurve> make_overlays(double q, double v0_kms, double inclination_deg,
                                        const OverlayOptions& opt = {});

}  // namespace sphdisc::observe
