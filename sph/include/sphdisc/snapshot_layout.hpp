#pragma once
// Names of the snapshot layout (GADGET-4 style HDF5, docs/conventions.md "Files"), shared
// by the writer (sph) and the reader (observe) so the two cannot drift apart.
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

// /PartType0 datasets
inline constexpr const char* kCoordinates = "Coordinates";     // N x 3
inline constexpr const char* kVelocities = "Velocities";       // N x 3, co-rotating frame
inline constexpr const char* kMasses = "Masses";               // N
inline constexpr const char* kInternalEnergy = "InternalEnergy";
inline constexpr const char* kDensity = "Density";
inline constexpr const char* kSmoothingLength = "SmoothingLength";
inline constexpr const char* kParticleIDs = "ParticleIDs";
}  // namespace sphdisc::layout
