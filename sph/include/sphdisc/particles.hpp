#pragma once
// Gas particles as a structure of arrays. The field list is declared once
// (SPHDISC_PARTICLE_FIELDS) and drives allocation, removal, reordering and
// checkpoints, so no field can be forgotten by one of them.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sphdisc {

// X(type, name, what)
#define SPHDISC_PARTICLE_FIELDS(X)                                              \
  X(double, x, "position x (co-rotating frame, d12)")                           \
  X(double, y, "position y")                                                    \
  X(double, z, "position z")                                                    \
  X(double, vx, "velocity x (co-rotating frame, v0)")                           \
  X(double, vy, "velocity y")                                                   \
  X(double, vz, "velocity z")                                                   \
  X(double, ax, "acceleration x without Coriolis")                              \
  X(double, ay, "acceleration y without Coriolis")                              \
  X(double, az, "acceleration z without Coriolis")                              \
  X(double, mass, "particle mass (rho0 d12^3)")                                 \
  X(double, density, "density by summation, Eq. 11 (rho0)")                     \
  X(double, internal_energy, "thermal energy per unit mass eps (v0^2)")         \
  X(double, du_dt, "d eps / dt, Eq. 8 (+ viscous heating)")                     \
  X(double, pressure, "gas pressure p = (gamma-1) rho eps, Eq. 4")              \
  X(double, sound_speed, "adiabatic sound speed")                               \
  X(double, smoothing_length, "h (fixed in the paper)")                         \
  X(double, grad_h, "Omega, the grad-h term (adaptive h only)")                 \
  X(double, dt_limit, "largest time-step this particle allows")                 \
  X(double, vhx, "half-step velocity x (leapfrog)")                             \
  X(double, vhy, "half-step velocity y")                                        \
  X(double, vhz, "half-step velocity z")                                        \
  X(double, u_half, "half-step thermal energy")                                 \
  X(std::uint64_t, id, "unique particle id")                                    \
  X(std::uint64_t, tick_start, "block steps: start of the current step, ticks") \
  X(std::uint64_t, tick_length, "block steps: length of the current step, ticks") \
  X(std::uint64_t, tick_neighbour, "block steps: shortest neighbour step at the last force time, ticks") \
  X(double, dt_signal, "block steps: shortest Courant step a neighbour's pair signal asked for")

struct Particles {
#define SPHDISC_DECLARE(type, name, what) std::vector<type> name;
  SPHDISC_PARTICLE_FIELDS(SPHDISC_DECLARE)
#undef SPHDISC_DECLARE

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);
  // Appends one particle with all fields zero and returns its index.
  std::size_t append();
  // Keeps the particles whose keep[i] is true, in their order.
  void compact(const std::vector<char>& keep);
  // Reorders all fields so that new[i] = old[order[i]].
  void permute(const std::vector<std::size_t>& order);
  // Bytes of particle storage per particle (all fields).
  static std::size_t bytes_per_particle();
};

}  // namespace sphdisc
