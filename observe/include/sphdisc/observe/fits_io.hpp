#pragma once
// FITS products (docs/conventions.md "Files"), written with cfitsio, atomically, with
// CHECKSUM/DATASUM in every HDU; each passes fitsverify and astropy.wcs.
//   trailed spectra: primary image, axis 1 CTYPE1 'VELO' (line-of-sight
//     velocity, CUNIT1 'km/s'), axis 2 CTYPE2 'PHASE' (evenly spaced only when
//     PHASEREG = T), plus binary table 'PHASES' (column PHASE) always.
//   Doppler maps: primary image, axis 1 CTYPE1 'VX', axis 2 CTYPE2 'VY', both
//     CUNIT 'km/s' (plain linear axes: astropy.wcs parses them without warnings
//     and does not rescale them, as it would a spectral 'VELO' axis to m/s).
//   line profiles: empty primary + table 'PROFILES': VELOCITY then one flux
//     column per phase, PHASE_<k>, with the phase in TTYPE's comment and PHASE<k>.
//   overlays: empty primary + table 'OVERLAYS': CURVE, VX, VY, X, Y.
// Keywords everywhere: INCLIN, MASSRAT, K1, K2, GAMMA (km/s), SCENE, SNAPSHOT,
// SIMTIME, ORIGIN, SWVERS, SWREV, CHECKSUM, DATASUM.
#include <string>
#include <vector>

#include "sphdisc/observe/overlays.hpp"
#include "sphdisc/observe/tomography.hpp"

namespace sphdisc::observe {

struct FitsMetadata {
  double inclination_deg = 90;
  double q = 1;
  double k1_kms = 0, k2_kms = 0, gamma_kms = 0;
  std::string scene;     // scene name or file
  std::string snapshot;  // snapshot file it came from
  double time = 0;       // snapshot time, code units
  std::string emissivity;  // one-line description of the law
};

void write_trailed_spectra_fits(const std::string& path, const TrailedSpectra& s,
                                const FitsMetadata& meta);
void write_line_profiles_fits(const std::string& path, const TrailedSpectra& s,
                              const FitsMetadata& meta);
// method: "model" or "fbp"; `note` lands in a COMMENT (e.g. the window).
void write_doppler_map_fits(const std::string& path, const DopplerMap& map,
                            const FitsMetadata& meta, const std::string& method,
                            const std::string& note = "");
void write_overlays_fits(const std::string& path, const std::vector<OverlayCurve>& curves,
                         const FitsMetadata& meta);

// CSV: velocity_kms, then phase_<value> columns (values as %.6g).
void write_line_profiles_csv(const std::string& path, const TrailedSpectra& s);
// CSV: curve,vx_kms,vy_kms,x,y
void write_overlays_csv(const std::string& path, const std::vector<OverlayCurve>& curves);

// Reads trailed spectra in the layout above (or any observed file following
// it: the first 2-D image HDU, VELO/VRAD/VOPT axis in km/s or m/s, phases from
// the PHASES table or else from the axis-2 WCS). Throws InputError naming the
// file, HDU and keyword.
TrailedSpectra read_trailed_spectra_fits(const std::string& path, FitsMetadata* meta = nullptr);
// Reads a Doppler map written by write_doppler_map_fits (for tests and tools).
DopplerMap read_doppler_map_fits(const std::string& path);

}  // namespace sphdisc::observe
