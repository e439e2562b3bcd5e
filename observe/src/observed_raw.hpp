#pragma once
// The observed-spectra readers' common ground (internal to observe): one
// spectrum as a file gives it, and the step every reader ends with, from raw
// spectra to continuum-normalised spectra on the common velocity grid.
#include <string>
#include <vector>

#include "sphdisc/observe/observed.hpp"

namespace sphdisc::observe::detail {

// One spectrum before normalisation: x is wavelength (Angstrom) or velocity (km/s), ascending.
struct RawSpectrum {
  std::string name;   // list entry or "row k"
  std::string where;  // "file" or "file:line" for messages
  std::vector<double> x, f;
  double phase = 0, width = 0;
};

// Normalises and rebins the raw spectra onto the common grid (observed.cpp):
// x ascending (a descending axis is reversed), the continuum polynomial
// divided out, phases checked, phase-binned if asked. `source` names the input
// in messages.
ObservedSpectra normalise_raw_spectra(std::vector<RawSpectrum> raws, bool wavelength_axis, double lambda0,
                                      const ObservedOptions& o, const std::string& source);

}  // namespace sphdisc::observe::detail
