#include "sphdisc/boundaries.hpp"

#include <cmath>

#include "sphdisc/error.hpp"

namespace sphdisc {

std::vector<Injector> make_injectors(const Scene& s, const Binary& b, double v_inj) {
  const Vec3 l1(b.l1(), 0, 0);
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
  } else if (s.dimensions == 3) {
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
  } else {
    throw InputError(s.source + ": [sph] dimensions: L1 injection needs 2 or 3 dimensions");
  }
  std::vector<Injector> out;
  for (const Vec3& d : dirs) out.push_back({l1 + radius * d, v_inj * d});
  return out;
}

}  // namespace sphdisc
