// Constructed initial conditions for verification scenes ([initial] setup).
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "sphdisc/analytic.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/simulation.hpp"

namespace sphdisc {
namespace {

double param(const Scene& s, const char* key) { return s.setup_params.at(key); }

double spacing_of(const Scene& s) {
  const double d = param(s, "spacing");
  return d > 0 ? d : s.h / 1.2;
}

// A cubic (square, linear) lattice filling [box_min, box_max) in the scene's
// dimensions, offset by half a spacing so a periodic box tiles exactly.
void fill_lattice(const Scene& s, Particles& p, double density, double u, double spacing) {
  int n[3] = {1, 1, 1};
  double d[3] = {0, 0, 0};
  double cell_volume = 1;
  for (int k = 0; k < s.dimensions; ++k) {
    const double len = s.box_max[k] - s.box_min[k];
    n[k] = std::max(1, static_cast<int>(std::lround(len / spacing)));
    d[k] = len / n[k];
    cell_volume *= d[k];
  }
  const double m = density * cell_volume;
  for (int iz = 0; iz < n[2]; ++iz)
    for (int iy = 0; iy < n[1]; ++iy)
      for (int ix = 0; ix < n[0]; ++ix) {
        const std::size_t k = p.append();
        p.x[k] = s.box_min[0] + (ix + 0.5) * d[0];
        p.y[k] = s.dimensions > 1 ? s.box_min[1] + (iy + 0.5) * d[1] : 0.0;
        p.z[k] = s.dimensions > 2 ? s.box_min[2] + (iz + 0.5) * d[2] : 0.0;
        p.mass[k] = m;
        p.internal_energy[k] = u;
        p.id[k] = k;
      }
}

}  // namespace

Particles make_initial_particles(const Scene& s, const Units&) {
  Particles p;
  const double g1 = s.gamma - 1.0;
  switch (s.setup) {
    case InitialSetup::kNone:
      break;
    case InitialSetup::kSod: {
      // Sod (1978): equal spacing on [x_min, x_max], the density jump carried by
      // the particle masses (fixed h keeps the same resolution on both sides).
      if (s.dimensions != 1) throw InputError(s.source + ": [initial] setup: sod needs [sph] dimensions = 1");
      const double dx = spacing_of(s), x0 = param(s, "x_min"), x1 = param(s, "x_max");
      const int n = static_cast<int>(std::lround((x1 - x0) / dx));
      for (int i = 0; i < n; ++i) {
        const double x = x0 + (i + 0.5) * dx;
        const bool left = x < 0;
        const double rho = left ? param(s, "rho_left") : param(s, "rho_right");
        const double pr = left ? param(s, "p_left") : param(s, "p_right");
        const std::size_t k = p.append();
        p.x[k] = x;
        p.mass[k] = rho * dx;
        p.internal_energy[k] = pr / (g1 * rho);
        p.id[k] = k;
      }
      break;
    }
    case InitialSetup::kLattice:
    case InitialSetup::kShearWave: {
      const double rho = param(s, "density"), pr = param(s, "pressure");
      fill_lattice(s, p, rho, pr / (g1 * rho), spacing_of(s));
      const double A = param(s, "amplitude");
      if (s.setup == InitialSetup::kShearWave) {
        // v_y = A sin(2 pi x / L): decays as exp(-nu k^2 t) under shear viscosity.
        const double L = s.box_max[0] - s.box_min[0];
        for (std::size_t i = 0; i < p.size(); ++i)
          p.vy[i] = A * std::sin(2.0 * M_PI * (p.x[i] - s.box_min[0]) / L);
      } else if (A > 0) {
        // Random velocities (seeded): a non-trivial flow for conservation tests.
        std::mt19937_64 rng(static_cast<std::uint64_t>(param(s, "seed")));
        std::uniform_real_distribution<double> U(-A, A);
        for (std::size_t i = 0; i < p.size(); ++i) {
          p.vx[i] = U(rng);
          if (s.dimensions > 1) p.vy[i] = U(rng);
          if (s.dimensions > 2) p.vz[i] = U(rng);
        }
      }
      break;
    }
    case InitialSetup::kRing: {
      // The spreading ring of Lynden-Bell & Pringle (1974), as Flebbe et al.
      // (1994) used it: a point mass 1, Keplerian velocities, and the analytic
      // surface density at tau0 = 12 nu t0 / R0^2 laid on concentric circles,
      // the lattice spacing at the peak.
      if (s.dimensions != 2) throw InputError(s.source + ": [initial] setup: ring needs [sph] dimensions = 2");
      if (s.frame != Frame::kPointMass) throw InputError(s.source + ": [initial] setup: ring needs [physics] frame = \"point_mass\"");
      const double R0 = param(s, "radius"), tau0 = param(s, "tau0"), M = param(s, "ring_mass");
      const double dr = spacing_of(s);
      const double u = param(s, "pressure") / (g1 * param(s, "density"));
      // Equal-mass particles (very unequal masses make the light tail particles
      // take the heavy ones' stresses and scatter) spaced alike in R and phi:
      // s(R) = sqrt(m / Sigma(R)), the lattice spacing at the peak, so that the
      // local layout is isotropic everywhere and an adaptive h keeps the same
      // neighbour count in the flanks as in the peak. (Circles a fixed dr apart
      // with fewer particles on each in the flanks leave them several dr apart
      // in azimuth: the kernel sums there are anisotropic and the stresses wrong.)
      // Circles end where Sigma falls below 1e-3 of its peak (2e-4 of the mass
      // lies beyond, at any resolution).
      double sigma_max = 0;
      for (int k = 1; k <= 3000; ++k) sigma_max = std::max(sigma_max, analytic::spreading_ring_sigma(1e-3 * k * R0, tau0, R0, M));
      const double m = sigma_max * dr * dr;
      auto spacing_at = [&](double r) {
        if (!(r > 0)) return std::numeric_limits<double>::infinity();
        return std::sqrt(m / std::max(analytic::spreading_ring_sigma(r, tau0, R0, M), 1e-300));
      };
      std::vector<std::pair<double, int>> circles;
      double placed = 0;
      // Circles at the peak outwards and inwards, each a local spacing from the
      // last (the spacing taken at the midpoint, by one fixed-point step).
      std::vector<double> radii{R0};
      for (int dir : {1, -1}) {
        double r = R0;
        for (;;) {
          const double s0 = spacing_at(r);
          const double r_next = r + dir * spacing_at(r + 0.5 * dir * s0);
          // (negated tests: a non-finite step ends the walk too)
          if (!(r_next > 0 && r_next <= 3.0 * R0 &&
                analytic::spreading_ring_sigma(r_next, tau0, R0, M) >= 1e-3 * sigma_max))
            break;
          radii.push_back(r_next);
          r = r_next;
        }
      }
      std::sort(radii.begin(), radii.end());
      for (double r : radii) {
        const int n_phi = static_cast<int>(std::lround(2 * M_PI * r / spacing_at(r)));
        if (n_phi < 1) continue;
        circles.emplace_back(r, n_phi);
        placed += n_phi * m;
      }
      if (circles.empty() || !(placed > 0))
        throw InputError(s.source + ": [initial] spacing: no circle of the ring holds a particle (spacing too large for the ring)");
      const double m_eq = m * M / placed;  // total mass exactly M
      // Under physical viscosity, the viscous radial drift (Lynden-Bell &
      // Pringle 1974; Pringle 1981 Eq. 2.6), v_R = -3 / (Sigma R^1/2) d(nu Sigma R^1/2)/dR,
      // with the scene's nu(R) (the initial c_s under the Shakura-Sunyaev law),
      // so that the torque does not start an epicyclic breathing of the ring.
      const double c_s = std::sqrt(s.gamma * g1 * u);
      auto nu_at = [&](double r) {
        if (!s.physical_viscosity) return 0.0;
        return s.viscosity_law == ViscosityLaw::kConstant ? s.nu : shakura_sunyaev_nu(s.alpha_ss, c_s, r, 1.0);
      };
      auto drift = [&](double r) {
        if (nu_at(r) == 0.0) return 0.0;
        const double e = 1e-4 * R0;
        auto g = [&](double x) { return nu_at(x) * analytic::spreading_ring_sigma(x, tau0, R0, M) * std::sqrt(x); };
        return -3.0 * (g(r + e) - g(r - e)) / (2 * e) / (analytic::spreading_ring_sigma(r, tau0, R0, M) * std::sqrt(r));
      };
      for (std::size_t k = 0; k < circles.size(); ++k) {
        const auto [r, n_phi] = circles[k];
        const double v = std::sqrt(1.0 / r), v_r = drift(r);
        for (int j = 0; j < n_phi; ++j) {
          const double ph = 2 * M_PI * (j + 0.5 * (k % 2)) / n_phi;
          const std::size_t i = p.append();
          p.x[i] = r * std::cos(ph);
          p.y[i] = r * std::sin(ph);
          p.vx[i] = -v * std::sin(ph) + v_r * std::cos(ph);
          p.vy[i] = v * std::cos(ph) + v_r * std::sin(ph);
          p.mass[i] = m_eq;
          p.internal_energy[i] = u;
          p.id[i] = i;
        }
      }
      break;
    }
  }
  return p;
}

}  // namespace sphdisc
