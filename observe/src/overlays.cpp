#include "sphdisc/observe/overlays.hpp"

#include <cmath>

#include "sphdisc/roche.hpp"

namespace sphdisc::observe {

double secondary_lobe_radius(const Binary& b, const Vec3& direction, double phi_crit) {
  // The cusp at L1 is the farthest point of the lobe from the secondary.
  return b.lobe_ray(Vec3(1, 0, 0), direction.normalized(), phi_crit, 1.0 - b.l1(), 2000);
}
std::vector<OverlayCurve> make_overlays(double q, double v0_kms, double inclination_deg,
                                        const OverlayOptions& opt) {
  const Binary b{q};
  const double si = std::sin(inclination_deg * M_PI / 180.0);
  const double scale = v0_kms * si;
  std::vector<OverlayCurve> out;
  auto add_point = [&](OverlayCurve& c, const Vec3& r, const Vec3& v_in) {
    c.x.push_back(r.x());
    c.y.push_back(r.y());
    c.vx.push_back(v_in.x() * scale);
    c.vy.push_back(v_in.y() * scale);
  };

  // Roche lobe of the secondary: gas at rest in the co-rotating frame moves
  // with the binary, v_in = Omega x (r - r_cm).
  OverlayCurve lobe{"roche_lobe_secondary", {}, {}, {}, {}};
  const double phi_crit = b.effective_potential(Vec3(b.l1(), 0, 0));
  for (int k = 0; k < opt.lobe_points; ++k) {
    const double a = 2 * M_PI * k / (opt.lobe_points - 1);
    // From the secondary to the critical equipotential; the cusp at L1 is the farthest point.
    const double r = b.lobe_ray(Vec3(1, 0, 0), Vec3(std::cos(a), std::sin(a), 0), phi_crit,
                                1.0 - b.l1(), 2000);
    const Vec3 p(1 + r * std::cos(a), r * std::sin(a), 0);
    add_point(lobe, p, b.inertial_velocity(p, Vec3::Zero()));
  }
  out.push_back(lobe);

  // Ballistic stream, then the Keplerian velocity about the primary at the
  // same positions: v_in = v_primary + sqrt(G M1 / r) e_phi (Omega = 1 units).
  OverlayCurve stream{"stream_ballistic", {}, {}, {}, {}};
  OverlayCurve kepler{"stream_keplerian", {}, {}, {}, {}};
  // Every 50th RK4 step (dt = 5e-3 between kept points): a few hundred points.
  const auto pts = ballistic_stream(b, opt.stream_v_start, opt.stream_r_min, 10.0, 1e-4, 50);
  const Vec3 v_primary = b.inertial_velocity(Vec3::Zero(), Vec3::Zero());
  double r_prev = 1e300;
  for (const auto& p : pts) {
    const double r = std::hypot(p.r.x(), p.r.y());
    if (r > r_prev + 1e-12) break;  // first pericentre: beyond it the stream hits the disc
    r_prev = r;
    add_point(stream, p.r, b.inertial_velocity(p.r, p.v_rot));
    const Vec3 e_phi(-p.r.y() / r, p.r.x() / r, 0);
    add_point(kepler, p.r, v_primary + std::sqrt(b.m1() / r) * e_phi);
  }
  out.push_back(stream);
  out.push_back(kepler);

  OverlayCurve primary{"primary", {}, {}, {}, {}}, secondary{"secondary", {}, {}, {}, {}};
  add_point(primary, Vec3::Zero(), v_primary);
  add_point(secondary, Vec3(1, 0, 0), b.inertial_velocity(Vec3(1, 0, 0), Vec3::Zero()));
  out.push_back(primary);
  out.push_back(secondary);
  return out;
}

}  // namespace sphdisc::observe
