#pragma once
// Gas particles as a structure of arrays. The field list is declared once
// (SPHDISC_PARTICLE_FIELDS) and drives allocation, removal, reordering,
// checkpoints, health checks, snapshot writing and reading and the export, so
// no field can be forgotten by one of them.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sphdisc/snapshot_layout.hpp"

namespace sphdisc {

// X(type, name, what, snapshot, column): `snapshot` names the /PartType0
// dataset that holds the field in snapshots (layout::GasDataset::k<snapshot>,
// snapshot_layout.hpp) and `column` its column there; None: not in snapshots.
// Users take what they need and end with `...`, so a new column breaks none.
#define SPHDISC_PARTICLE_FIELDS(X)                                                         \
  X(double, x, "position x (co-rotating frame, d12)", Coordinates, 0)                      \
  X(double, y, "position y", Coordinates, 1)                                               \
  X(double, z, "position z", Coordinates, 2)                                               \
  X(double, vx, "velocity x (co-rotating frame, v0)", Velocities, 0)                       \
  X(double, vy, "velocity y", Velocities, 1)                                               \
  X(double, vz, "velocity z", Velocities, 2)                                               \
  X(double, ax, "acceleration x without Coriolis", None, 0)                                \
  X(double, ay, "acceleration y without Coriolis", None, 0)                                \
  X(double, az, "acceleration z without Coriolis", None, 0)                                \
  X(double, mass, "particle mass (rho0 d12^3)", Masses, 0)                                 \
  X(double, density, "density by summation, Eq. 11 (rho0)", Density, 0)                    \
  X(double, internal_energy, "thermal energy per unit mass eps (v0^2)", InternalEnergy, 0) \
  X(double, du_dt, "d eps / dt, Eq. 8 (+ viscous heating)", None, 0)                       \
  X(double, heating, "d eps / dt of dissipation alone: artificial + physical viscous heating", DissipationRate, 0) \
  X(double, pressure, "gas pressure p = (gamma-1) rho eps, Eq. 4", Pressure, 0)            \
  X(double, sound_speed, "adiabatic sound speed", SoundSpeed, 0)                           \
  X(double, smoothing_length, "h (fixed in the paper)", SmoothingLength, 0)                \
  X(double, grad_h, "Omega, the grad-h term (adaptive h only)", None, 0)                   \
  X(double, dt_limit, "largest time-step this particle allows", None, 0)                   \
  X(double, vhx, "half-step velocity x (leapfrog)", None, 0)                               \
  X(double, vhy, "half-step velocity y", None, 0)                                          \
  X(double, vhz, "half-step velocity z", None, 0)                                          \
  X(double, u_half, "half-step thermal energy", None, 0)                                   \
  X(std::uint64_t, id, "unique particle id", ParticleIDs, 0)                               \
  X(std::uint64_t, tick_start, "block steps: start of the current step, ticks", None, 0)   \
  X(std::uint64_t, tick_length, "block steps: length of the current step, ticks", None, 0)   \
  X(std::uint64_t, tick_neighbour, "block steps: shortest neighbour step at the last force time, ticks (0: no neighbour)", None, 0) \
  X(double, dt_signal, "block steps: shortest Courant step a neighbour's pair signal asked for", None, 0) \
  X(std::uint64_t, order_key, "sort key of the particle's place in the array (kept by every process alike)", None, 0)

namespace detail {
// Every column of every snapshot dataset is filled by exactly one field.
constexpr bool snapshot_columns_complete() {
  for (const auto& d : layout::kGasDatasets) {
    unsigned long long filled = 0;
    std::size_t count = 0;
#define SPHDISC_COLUMN(type, name, what, snapshot, column) \
  if (layout::GasDataset::k##snapshot == d.id) {         \
    filled |= 1ull << (column);                          \
    ++count;                                             \
  }
    SPHDISC_PARTICLE_FIELDS(SPHDISC_COLUMN)
#undef SPHDISC_COLUMN
    if (count != d.columns || filled != (1ull << d.columns) - 1) return false;
  }
  return true;
}
}  // namespace detail
static_assert(detail::snapshot_columns_complete(),
              "SPHDISC_PARTICLE_FIELDS must fill each column of each layout::kGasDatasets entry once");

struct Particles {
#define SPHDISC_DECLARE(type, name, ...) std::vector<type> name;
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
