#pragma once
// Names of the snapshot layout (GADGET-4 style HDF5, docs/file-formats.md), shared
// by the writer (sph) and the reader (observe) so the two cannot drift apart.
// Which particle field goes into which /PartType0 dataset (and column) is said
// once, in SPHDISC_PARTICLE_FIELDS (particles.hpp); the datasets themselves,
// their order in the file, units and reading rules are kGasDatasets below.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sphdisc::layout {
inline constexpr const char* kHeader = "/Header";
inline constexpr const char* kUnits = "/Units";
inline constexpr const char* kParameters = "/Parameters";
inline constexpr const char* kGas = "/PartType0";

// /Header attributes
inline constexpr const char* kTime = "Time";
inline constexpr const char* kNumPartThisFile = "NumPart_ThisFile";
inline constexpr const char* kNumPartTotal = "NumPart_Total";
inline constexpr const char* kMassTable = "MassTable";
inline constexpr const char* kMassRatio = "MassRatio";
inline constexpr const char* kGamma = "Gamma";
inline constexpr const char* kMeanMolecularWeight = "MeanMolecularWeight";  // optional, default 1
inline constexpr const char* kFrameOmega = "FrameOmega";  // optional, default 1 (code units)
inline constexpr const char* kDimensions = "Dimensions";  // optional, default 3

// /Units attributes
inline constexpr const char* kUnitLength = "UnitLength_in_cm";
inline constexpr const char* kUnitMass = "UnitMass_in_g";
inline constexpr const char* kUnitVelocity = "UnitVelocity_in_cm_per_s";

// /Parameters: the scene's record (section.key -> text, the scene key table,
// scene_keys.hpp) and the run's provenance. The names readers look up; each
// scene key among them is checked against the table by a test.
inline constexpr const char* kParamSceneFile = "scene_file";
inline constexpr const char* kParamInjectionVelocity = "injection.velocity_kms";
inline constexpr const char* kParamViscosityEnabled = "viscosity.enabled";
inline constexpr const char* kParamAlphaSs = "viscosity.alpha_ss";
inline constexpr const char* kReadSceneKeys[] = {kParamInjectionVelocity, kParamViscosityEnabled, kParamAlphaSs};

// /PartType0 datasets
inline constexpr const char* kCoordinates = "Coordinates";     // N x 3
inline constexpr const char* kVelocities = "Velocities";       // N x 3, co-rotating frame
inline constexpr const char* kMasses = "Masses";               // N
inline constexpr const char* kInternalEnergy = "InternalEnergy";
inline constexpr const char* kDensity = "Density";
inline constexpr const char* kSmoothingLength = "SmoothingLength";
inline constexpr const char* kParticleIDs = "ParticleIDs";
inline constexpr const char* kPressure = "Pressure";
inline constexpr const char* kSoundSpeed = "SoundSpeed";

// The /PartType0 datasets filled from particle fields. kNone: a field that
// snapshots do not hold (integration state, kept in checkpoints only).
enum class GasDataset {
  kNone = -1,
  kCoordinates,
  kVelocities,
  kMasses,
  kDensity,
  kInternalEnergy,
  kSmoothingLength,
  kParticleIDs,
  kPressure,
  kSoundSpeed,
};

// The code unit a dataset is in; its factor to cgs comes from the run's units.
enum class Unit { kNone, kLength, kVelocity, kMass, kDensity, kSpecificEnergy, kPressure };

struct GasDatasetInfo {
  GasDataset id;
  const char* name;
  std::size_t columns;
  Unit unit;
  const char* units;  // the dataset's "units" attribute
  bool required;      // a reader refuses a file without it (other codes may omit the rest)
  bool positive;      // a reader refuses a value <= 0
};

// In the order they are written.
inline constexpr GasDatasetInfo kGasDatasets[] = {
    {GasDataset::kCoordinates, kCoordinates, 3, Unit::kLength, "d12", true, false},
    {GasDataset::kVelocities, kVelocities, 3, Unit::kVelocity, "v0 (co-rotating frame)", true, false},
    {GasDataset::kMasses, kMasses, 1, Unit::kMass, "rho0 d12^3", true, true},
    {GasDataset::kDensity, kDensity, 1, Unit::kDensity, "rho0", false, false},
    {GasDataset::kInternalEnergy, kInternalEnergy, 1, Unit::kSpecificEnergy, "v0^2", true, true},
    {GasDataset::kSmoothingLength, kSmoothingLength, 1, Unit::kLength, "d12", false, false},
    {GasDataset::kParticleIDs, kParticleIDs, 1, Unit::kNone, "", false, false},
    {GasDataset::kPressure, kPressure, 1, Unit::kPressure, "rho0 v0^2", false, false},
    {GasDataset::kSoundSpeed, kSoundSpeed, 1, Unit::kVelocity, "v0", false, false},
};

constexpr const GasDatasetInfo& gas_dataset(GasDataset d) {
  for (const auto& g : kGasDatasets)
    if (g.id == d) return g;
  return kGasDatasets[0];  // unreachable for a listed dataset
}

// A dataset's values, row-major N x columns, in the type of its fields.
struct DatasetValues {
  std::vector<double> real;
  std::vector<std::uint64_t> integer;
  std::vector<double>& of(const std::vector<double>&) { return real; }
  std::vector<std::uint64_t>& of(const std::vector<std::uint64_t>&) { return integer; }
};

// One field into column `col` of N x cols rows, and back.
template <class Row, class Field>
void put_column(std::vector<Row>& rows, const std::vector<Field>& field, std::size_t col, std::size_t cols) {
  rows.resize(field.size() * cols);
  for (std::size_t i = 0; i < field.size(); ++i) rows[i * cols + col] = static_cast<Row>(field[i]);
}
template <class T>
void take_column(const std::vector<T>& rows, std::vector<T>& field, std::size_t col, std::size_t cols) {
  field.resize(rows.size() / cols);
  for (std::size_t i = 0; i < field.size(); ++i) field[i] = rows[i * cols + col];
}
}  // namespace sphdisc::layout
