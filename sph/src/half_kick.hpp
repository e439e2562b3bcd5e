#pragma once
// Half kick v' = v + dt_half (a - 2 Omega x v_mid) with v_mid = (v + v')/2: the
// Coriolis rotation is applied implicitly (a Cayley map), so it does no work
// and the scheme stays time-symmetric with the velocity-dependent force. One
// particle's, for the global step's loops and the block steps' alike.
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

}  // namespace sphdisc
