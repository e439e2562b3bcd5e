#include "sphdisc/boundaries.hpp"

#include <cmath>

#include "sphdisc/error.hpp"

namespace sphdisc {

namespace {

// Offset from L1 and unit direction of each injector.
struct Placement {
  Vec3 offset, dir;
};

// The paper's layout: one injector on the axis, then rings of 6, 12, ... at
// polar angles up to aperture/2, on the cap distance_h x h about L1.
std::vector<Placement> paper_placements(const Scene& s) {
  const Vec3 axis(-1, 0, 0);  // towards the primary
  const double radius = s.injector_distance_h * s.h;
  const double theta_max = 0.5 * s.injector_aperture_deg * M_PI / 180.0;
  const int n = s.injector_count;
  std::vector<Vec3> dirs;
  if (s.dimensions == 2) {
    for (int k = 0; k < n; ++k) {
      const double th = n == 1 ? 0.0 : -theta_max + 2.0 * theta_max * k / (n - 1);
      dirs.emplace_back(-std::cos(th), std::sin(th), 0.0);
    }
  } else {
    int rings = 0;
    while (1 + 3 * rings * (rings + 1) < n) ++rings;
    dirs.push_back(axis);
    for (int r = 1; r <= rings && static_cast<int>(dirs.size()) < n; ++r) {
      const int m = std::min(6 * r, n - static_cast<int>(dirs.size()));
      const double th = theta_max * r / rings;
      for (int k = 0; k < m; ++k) {
        const double ph = 2.0 * M_PI * (k + 0.5 * (r % 2)) / m;
        dirs.emplace_back(-std::cos(th), std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph));
      }
    }
  }
  std::vector<Placement> out;
  for (const Vec3& d : dirs) out.push_back({radius * d, d});
  return out;
}

// The nozzle: a lattice across the stream (a line in 2-D, hexagonal in 3-D,
// one row in the orbital plane) of spacing kNozzleSpacing x h, keeping the
// points within nozzle_radius of the axis, each lifted onto the sphere of
// radius nozzle_distance about L1 (lateral offsets kept: chords between
// injectors are never shorter than the lattice spacing).
std::vector<Placement> nozzle_placements(const Scene& s) {
  const double R = s.nozzle_radius, D = s.nozzle_distance();
  const double a = kNozzleSpacing * s.h;
  const int n = static_cast<int>(std::floor(R / a)) + 1;
  std::vector<Placement> out;
  auto add = [&](double y, double z) {
    if (y * y + z * z > R * R) return;
    const Vec3 d(-std::sqrt(D * D - y * y - z * z), y, z);
    out.push_back({d, d.normalized()});
  };
  if (s.dimensions == 2) {
    for (int i = -n; i <= n; ++i) add(i * a, 0.0);
  } else {
    const double row = 0.5 * std::sqrt(3.0) * a;
    const int rows = static_cast<int>(std::floor(R / row)) + 1;
    for (int j = -rows; j <= rows; ++j)
      for (int i = -n - rows; i <= n + rows; ++i) add((i + 0.5 * j) * a, j * row);
  }
  return out;
}

}  // namespace

std::vector<Injector> make_injectors(const Scene& s, const Binary& b, double v_inj) {
  if (s.dimensions != 2 && s.dimensions != 3)
    throw InputError(s.source + ": [sph] dimensions: L1 injection needs 2 or 3 dimensions");
  const Vec3 l1(b.l1(), 0, 0);
  const std::vector<Placement> at =
      s.injector_layout == InjectorLayout::kNozzle ? nozzle_placements(s) : paper_placements(s);
  std::vector<Injector> out;
  for (const Placement& p : at) out.push_back({l1 + p.offset, v_inj * p.dir});
  return out;
}

double injected_particle_mass(const Scene& s, std::size_t n_injectors) {
  if (s.particle_mass > 0) return s.particle_mass;
  if (s.injector_layout != InjectorLayout::kNozzle || n_injectors == 0) return std::pow(s.h, s.dimensions);
  // Each injector releases a particle per h of stream (the "no particle within
  // h" rule), so the nozzle's n injectors carry n m v_inj / h; setting that to
  // rho A v_inj (A the nozzle's cross-section) makes the flux independent of h
  // and of how many lattice points fit.
  const double area = s.dimensions == 2 ? 2.0 * s.nozzle_radius : M_PI * s.nozzle_radius * s.nozzle_radius;
  return s.injection_density * area * s.h / static_cast<double>(n_injectors);
}

}  // namespace sphdisc
