#pragma once
// Runtime health of a run (docs/robustness.md): non-finite particle values, a
// collapsing time-step, a runaway particle count; and the memory a scene needs.
#include <cstddef>
#include <string>

#include "sphdisc/error.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

namespace sphdisc {

// A run stopped because its state is no longer physical. Exit code 1.
struct HealthError : RuntimeError {
  explicit HealthError(const std::string& what) : RuntimeError(what) {}
};

// Throws HealthError naming the time and step and, for a non-finite value, the
// particle id and field (the first in field-list order, then index order);
// also when next_dt() < scene [time] min_dt or N > [sph] max_particles.
void check_health(const Simulation& sim);

struct MemoryEstimate {
  std::size_t particles = 0;   // expected particle count
  std::size_t bytes = 0;       // particle arrays, grid and transient copies
  std::size_t available = 0;   // MemAvailable from /proc/meminfo (0: unknown)
  std::string basis;           // how `particles` was estimated, for the start-up line
};

// An estimate, made without allocating anything: the particles of the initial
// setup (lattices counted from their box and spacing) plus, with L1 injection,
// the particles that fill a flared disc of radius outer_radius and half
// thickness max(3 h, 0.1 outer_radius) at one particle per h^3, capped at
// max_particles. Bytes per particle: Particles::bytes_per_particle() plus the
// cell order, a reorder copy, (physical viscosity) the stress arrays and twice
// the in-memory image of a checkpoint while it is written.
MemoryEstimate estimate_memory(const Scene& s);

// MemAvailable in bytes, 0 if /proc/meminfo cannot be read.
std::size_t memory_available_bytes();

// Throws InputError naming the scene file when the estimate exceeds MemAvailable.
void refuse_if_too_large(const Scene& s, const MemoryEstimate& m);

}  // namespace sphdisc
