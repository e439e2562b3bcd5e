#pragma once
// `sphdisc compare MODEL OBSERVED`: what each file is, decided from its content, and the matching
// comparison (compare.hpp), with JSON, residual FITS and PNG written atomically into a directory.
//   MODEL      OBSERVED           comparison
//   map        map                maps, regridded and normalised
//   spectra    spectra            data space: systemic shift, flux scale, instrument fitted/applied
//   map        spectra            the map forward-projected at the observed phases, data space
//   snapshot   spectra            line profiles at the observed phases and inclination, data space
//   snapshot   map                the snapshot's model Doppler map on the observed grid, maps
// Spectra are a trailed-spectra FITS (velocity or wavelength axis) or an ASCII list set.
#include <string>
#include <vector>

#include "sphdisc/observe/compare.hpp"
#include "sphdisc/observe/observed_tomogram.hpp"

namespace sphdisc::observe {

enum class FileKind { kSnapshot, kMap, kSpectra };
// HDF5 signature: snapshot; FITS with CTYPE1 'VX': map; other FITS or text: spectra.
FileKind detect_file_kind(const std::string& path);

struct CompareFilesOptions {
  ObservedTomogramOptions observed;   // ingestion of observed spectra (rest wavelength, ...)
  SpectraCompareOptions spectra;      // instrument, gamma fit
  double map_sigma = 0;               // maps: per-pixel sigma (0: rms of the observed map)
  double inclination_deg = 0;         // snapshot models: required
  int exposure_substeps = 5;          // snapshot / map models: spectra averaged over exposures
};

struct CompareFilesResult {
  std::string kind;                   // "maps" or "spectra"
  MapComparison maps;
  SpectraComparison spectra;
  std::vector<std::string> files;
  std::string json;
};

CompareFilesResult compare_files(const std::string& model, const std::string& observed,
                                 const CompareFilesOptions& options, const std::string& out_dir);

}  // namespace sphdisc::observe
