#pragma once
// A disc snapshot as the observables library sees it: read from an HDF5 file in
// the GADGET-4 layout (docs/file-formats.md), from sphdisc or any other SPH code.
#include <cstdint>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "sphdisc/particles.hpp"
#include "sphdisc/snapshot_layout.hpp"

namespace sphdisc::observe {

// Particle fields that snapshots do not hold are this empty type in Snapshot.
struct NotInSnapshots {};
template <class T, layout::GasDataset D>
using SnapshotField = std::conditional_t<D == layout::GasDataset::kNone, NotInSnapshots, std::vector<T>>;

struct Snapshot {
  std::string source;        // file it was read from (for messages)
  double time = 0;           // code units (d12 / v0)
  double q = 1;              // M2 / M1
  double gamma = 5.0 / 3.0;
  double mean_molecular_weight = 1.0;
  double frame_omega = 1.0;  // angular velocity of the frame, code units
  int dimensions = 3;
  double unit_length_cm = 1e11;
  double unit_mass_g = 1e24;
  double unit_velocity_cms = 1.0;

  // The particle fields that snapshots hold (SPHDISC_PARTICLE_FIELDS: x, y, z,
  // vx, vy, vz, mass, density, internal_energy, pressure, sound_speed,
  // smoothing_length, id), structure of arrays, co-rotating frame, origin at
  // the primary, code units. Those of datasets a file may omit (all but
  // Coordinates, Velocities, Masses, InternalEnergy) are empty when it does.
#define SPHDISC_SNAPSHOT_FIELD(type, name, what, snapshot, column) \
  SnapshotField<type, layout::GasDataset::k##snapshot> name;
  SPHDISC_PARTICLE_FIELDS(SPHDISC_SNAPSHOT_FIELD)
#undef SPHDISC_SNAPSHOT_FIELD
  // /Parameters attributes as text (e.g. "injection.velocity_kms" -> "130",
  // "scene_file"); empty when the file has no such group. Numbers are printed
  // with %.17g.
  std::map<std::string, std::string> parameters;

  std::size_t size() const { return x.size(); }
  // Temperature in K from InternalEnergy: T = (gamma-1) mu m_p u / k_B (Eq. 4).
  double temperature_K(std::size_t i) const;
  // Code velocity unit in km/s.
  double velocity_unit_kms() const { return unit_velocity_cms * 1e-5; }
};

// The values of /PartType0 dataset d as the snapshot holds them: N rows of its
// columns, row-major; empty where the file had none. IDs become doubles (exact
// below 2^53).
std::vector<double> snapshot_values(const Snapshot& s, layout::GasDataset d);

// Reads a snapshot. Throws InputError naming the file and the missing or
// malformed group, attribute or dataset.
Snapshot read_snapshot(const std::string& path);

}  // namespace sphdisc::observe
