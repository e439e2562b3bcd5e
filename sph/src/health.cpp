#include "sphdisc/health.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <type_traits>

namespace sphdisc {
namespace {

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string when(const Simulation& sim) {
  return "t = " + num(sim.time()) + " (step " + std::to_string(sim.steps()) + ")";
}

// Index of the first non-finite value of a field, or n.
template <class T>
std::size_t first_non_finite(const std::vector<T>& v) {
  if constexpr (std::is_floating_point_v<T>) {
    bool bad = false;
    // A reduction first (vectorises), the search only when something is wrong.
    for (const T x : v) bad |= !std::isfinite(x);
    if (bad)
      for (std::size_t i = 0; i < v.size(); ++i)
        if (!std::isfinite(v[i])) return i;
  }
  return v.size();
}

double gib(std::size_t b) { return static_cast<double>(b) / (1024.0 * 1024.0 * 1024.0); }

}  // namespace

void check_health(const Simulation& sim) {
  const Particles& p = sim.particles();
  const Scene& s = sim.scene();
#define SPHDISC_CHECK_FIELD(type, name, what, ...)                                                \
  if (const std::size_t i = first_non_finite(p.name); i < p.name.size())                     \
    throw HealthError(when(sim) + ": particle id " + std::to_string(p.id[i]) + " (index " +   \
                      std::to_string(i) + "): field " #name " (" what ") is " +               \
                      (std::isnan(static_cast<double>(p.name[i])) ? "NaN" : "infinite"));
  SPHDISC_PARTICLE_FIELDS(SPHDISC_CHECK_FIELD)
#undef SPHDISC_CHECK_FIELD
  if (p.size() > 0 && sim.next_dt() < s.min_dt) {
    // Name the particle that sets the step: that is where to look (spread
    // over processes, the process that holds it says so).
    const auto it = std::min_element(p.dt_limit.begin(), p.dt_limit.end());
    const std::size_t i = static_cast<std::size_t>(it - p.dt_limit.begin());
    if (!sim.spread() || *it <= sim.next_dt())
      throw HealthError(when(sim) + ": time-step " + num(sim.next_dt()) + " fell below [time] min_dt = " +
                        num(s.min_dt) + " (limited by particle id " + std::to_string(p.id[i]) + ")");
  }
  if (sim.total_particles() > s.max_particles)
    throw HealthError(when(sim) + ": " + std::to_string(sim.total_particles()) +
                      " particles exceed [sph] max_particles = " + std::to_string(s.max_particles));
}

MemoryEstimate estimate_memory(const Scene& s) {
  MemoryEstimate m;
  const double spacing = s.setup_params.count("spacing") && s.setup_params.at("spacing") > 0
                             ? s.setup_params.at("spacing") : s.h / 1.2;
  double n = 0;
  std::string basis;
  switch (s.setup) {
    case InitialSetup::kNone:
      break;
    case InitialSetup::kLattice:
    case InitialSetup::kShearWave: {
      n = 1;
      for (int k = 0; k < s.dimensions; ++k)
        n *= std::max(1.0, std::round((s.box_max[k] - s.box_min[k]) / spacing));
      basis = "initial lattice";
      break;
    }
    case InitialSetup::kSod:
      n = 2.0 * (s.setup_params.at("x_max") - s.setup_params.at("x_min")) / spacing;
      basis = "initial tube";
      break;
    case InitialSetup::kRing: {
      const double r = 3.0 * s.setup_params.at("radius");
      n = M_PI * r * r / (spacing * spacing);
      basis = "initial ring";
      break;
    }
  }
  if (s.injection) {
    const double R = s.outer_radius;
    const double half = std::max(3.0 * s.h, 0.1 * R);
    double disc = M_PI * R * R * 2.0 * half / std::pow(s.h, 3);
    if (s.dimensions == 2) disc = M_PI * R * R / (s.h * s.h);
    n += std::min(disc, static_cast<double>(s.max_particles));
    basis += std::string(basis.empty() ? "" : " + ") + "disc filled to outer_radius at one particle per h^3";
  }
  n = std::min(n, 1e18);
  m.particles = static_cast<std::size_t>(n);
  // Per particle: the fields, the grid's cell order, one field-sized copy while
  // reordering or compacting, the viscous stress arrays when present, and a
  // checkpoint's file image twice while it is written (built in memory, then
  // copied out: h5_memory_file.hpp).
  const double fields = static_cast<double>(Particles::bytes_per_particle());
  double per = fields + 8.0 + 8.0 + (s.physical_viscosity ? 7.0 * 8.0 : 0.0) + 2.0 * fields;
  // Grid: one offset per cell, cells 2h wide over the domain (the sphere of
  // outer_radius in the binary frame, the box otherwise).
  double cells = 1;
  for (int k = 0; k < s.dimensions; ++k) {
    const double len = s.frame == Frame::kNone ? s.box_max[k] - s.box_min[k] : 2.0 * s.outer_radius;
    cells *= std::max(1.0, len / (2.0 * s.h));
  }
  const double bytes = n * per + 8.0 * cells + 64.0 * 1024 * 1024;  // + the program itself
  m.bytes = static_cast<std::size_t>(std::min(bytes, 1e19));
  m.available = memory_available_bytes();
  m.basis = basis.empty() ? "no particles at t = 0" : basis;
  return m;
}

std::size_t memory_available_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::size_t kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024;
  return 0;
}

void refuse_if_too_large(const Scene& s, const MemoryEstimate& m) {
  if (m.available > 0 && m.bytes > m.available) {
    std::ostringstream o;
    o.precision(3);
    o << s.source << ": [sph] h / [initial] / max_particles: the run needs an estimated "
      << gib(m.bytes) << " GiB (" << m.particles << " particles, " << m.basis
      << "), more than the " << gib(m.available)
      << " GiB available (MemAvailable); coarsen h or lower [sph] max_particles";
    throw InputError(o.str());
  }
}

}  // namespace sphdisc
