#include "sphdisc/roche.hpp"

#include <cmath>
#include <stdexcept>

namespace sphdisc {

double Binary::gravitational_potential(const Vec3& r) const {
  const double r1 = r.norm();
  const double r2 = (r - Vec3(1, 0, 0)).norm();
  return -m1() / r1 - m2() / r2;
}

Vec3 Binary::gravitational_acceleration(const Vec3& r) const {
  const Vec3 d2 = r - Vec3(1, 0, 0);
  const double r1 = r.norm(), r2 = d2.norm();
  return -m1() / (r1 * r1 * r1) * r - m2() / (r2 * r2 * r2) * d2;
}

double Binary::effective_potential(const Vec3& r) const {
  const double dx = r.x() - x_cm();
  return gravitational_potential(r) - 0.5 * (dx * dx + r.y() * r.y());
}

Vec3 Binary::effective_potential_gradient(const Vec3& r) const {
  return -gravitational_acceleration(r) - Vec3(r.x() - x_cm(), r.y(), 0.0);
}

double Binary::jacobi_constant(const Vec3& r, const Vec3& v_rot) const {
  return 0.5 * v_rot.squaredNorm() + effective_potential(r);
}

double Binary::l1() const {
  // dPhi_eff/dx on the axis between the stars: m1/x^2 - m2/(1-x)^2 - (x - x_cm).
  // It runs from +inf at x -> 0 to -inf at x -> 1 and is monotonic there, so
  // bisection to machine precision is safe for any q > 0.
  auto f = [this](double x) { return m1() / (x * x) - m2() / ((1 - x) * (1 - x)) - (x - x_cm()); };
  double lo = 1e-9, hi = 1.0 - 1e-9;
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double Binary::lobe_ray(const Vec3& c, const Vec3& dir, double phi_crit, double rmax,
                        int steps) const {
  const double step = rmax / steps;
  double r = 1e-6;
  while (r < rmax) {
    const double rn = r + step;
    if (effective_potential(c + rn * dir) >= phi_crit) {
      double lo = r, hi = rn;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (effective_potential(c + mid * dir) >= phi_crit ? hi : lo) = mid;
      }
      return 0.5 * (lo + hi);
    }
    r = rn;
  }
  return rmax;
}

namespace {

// Gauss-Legendre nodes/weights on [-1, 1] (Newton iteration on P_n).
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), pp = 0;
    for (int it = 0; it < 100; ++it) {
      double p1 = 1, p2 = 0;
      for (int j = 0; j < n; ++j) {
        const double p3 = p2;
        p2 = p1;
        p1 = ((2.0 * j + 1) * z * p2 - j * p3) / (j + 1);
      }
      pp = n * (z * p1 - p2) / (z * z - 1);
      const double dz = p1 / pp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    x[i] = z;
    w[i] = 2.0 / ((1 - z * z) * pp * pp);
  }
}

double lobe_volume_radius(const Binary& b, const Vec3& centre, double towards_other) {
  const double phi_crit = b.effective_potential(Vec3(b.l1(), 0, 0));
  const double rmax = std::abs(b.l1() - centre.x()) * 1.0000001;
  // Polar axis along x (towards the other star): the cusp at L1 sits on the pole,
  // where the integrand is smooth in cos(theta).
  std::vector<double> mu, wmu;
  gauss_legendre(48, mu, wmu);
  const int nphi = 48;
  double vol = 0;
  for (std::size_t i = 0; i < mu.size(); ++i) {
    const double st = std::sqrt(1 - mu[i] * mu[i]);
    for (int k = 0; k < nphi; ++k) {
      const double ph = 2 * M_PI * (k + 0.5) / nphi;
      const Vec3 dir(towards_other * mu[i], st * std::cos(ph), st * std::sin(ph));
      const double r = b.lobe_ray(centre, dir, phi_crit, rmax);
      vol += wmu[i] * (2 * M_PI / nphi) * r * r * r / 3.0;
    }
  }
  return std::cbrt(3.0 * vol / (4.0 * M_PI));
}
}  // namespace

double Binary::roche_lobe_radius_primary() const {
  return lobe_volume_radius(*this, Vec3(0, 0, 0), +1.0);
}
double Binary::roche_lobe_radius_secondary() const {
  return lobe_volume_radius(*this, Vec3(1, 0, 0), -1.0);
}

bool Binary::inside_primary_lobe(const Vec3& r) const {
  const double phi_crit = effective_potential(Vec3(l1(), 0, 0));
  return r.x() < l1() && effective_potential(r) < phi_crit && r.norm() < l1() * 1.5;
}

double eggleton_radius(double q_star) {
  const double q23 = std::cbrt(q_star * q_star);
  return 0.49 * q23 / (0.6 * q23 + std::log(1.0 + std::cbrt(q_star)));
}

std::vector<StreamPoint> ballistic_stream(const Binary& b, double v_start, double r_min,
                                          double t_max, double dt, int keep_every) {
  // Equation of motion in the rotating frame: a = -grad Phi_eff - 2 Omega x v.
  auto accel = [&b](const Vec3& r, const Vec3& v) {
    return Vec3(-b.effective_potential_gradient(r) - 2.0 * Vec3(-v.y(), v.x(), 0.0));
  };
  // Start just inside L1: a tiny offset breaks the saddle's symmetry.
  Vec3 r(b.l1() - 1e-4, 0, 0), v(-v_start, 0, 0);
  std::vector<StreamPoint> out;
  out.push_back({0.0, r, v});
  double t = 0;
  for (long n = 1; t < t_max; ++n) {
    const Vec3 k1v = accel(r, v), k1r = v;
    const Vec3 k2v = accel(r + 0.5 * dt * k1r, v + 0.5 * dt * k1v), k2r = v + 0.5 * dt * k1v;
    const Vec3 k3v = accel(r + 0.5 * dt * k2r, v + 0.5 * dt * k2v), k3r = v + 0.5 * dt * k2v;
    const Vec3 k4v = accel(r + dt * k3r, v + dt * k3v), k4r = v + dt * k3v;
    r += dt / 6.0 * (k1r + 2 * k2r + 2 * k3r + k4r);
    v += dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    t += dt;
    if (n % keep_every == 0) out.push_back({t, r, v});
    if (r.norm() < r_min) {
      out.push_back({t, r, v});
      break;
    }
  }
  return out;
}

}  // namespace sphdisc
