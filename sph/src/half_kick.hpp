#pragma once
// Half kick v' = v + dt_half (a - 2 Omega x v_mid) with v_mid = (v + v')/2: the
// Coriolis rotation is applied implicitly (a Cayley map), so it does no work
// and the scheme stays time-symmetric with the velocity-dependent force. One
// particle's, for the global step's loops and the block steps' alike.
#include <algorithm>
#include <cstddef>

#include "sphdisc/particles.hpp"

namespace sphdisc {

inline void half_kick(double c, bool coriolis, double ax, double ay, double az, double& vx, double& vy,
                      double& vz) {
  if (coriolis) {
    const double bx = vx + c * ax + c * vy, by = vy + c * ay - c * vx;
    const double inv = 1.0 / (1.0 + c * c);
    vx = (bx + c * by) * inv;
    vy = (by - c * bx) * inv;
  } else {
    vx += c * ax;
    vy += c * ay;
  }
  vz += c * az;
}

// The closing half kick of particle i's step (length 2 half): v from the
// midpoint velocity vh and the new accelerations, u from u_half and the new
// du/dt, floored at 1e-3 u_half. Returns whether the floor was taken.
inline bool closing_kick(Particles& p, std::size_t i, double half, bool coriolis) {
  p.vx[i] = p.vhx[i];
  p.vy[i] = p.vhy[i];
  p.vz[i] = p.vhz[i];
  half_kick(half, coriolis, p.ax[i], p.ay[i], p.az[i], p.vx[i], p.vy[i], p.vz[i]);
  const double u = p.u_half[i] + half * p.du_dt[i], floor = 1e-3 * p.u_half[i];
  p.internal_energy[i] = std::max(u, floor);
  return u < floor;
}

}  // namespace sphdisc
