#pragma once
// Quick-look PNGs, drawn with PLplot (sphdisc/observe/plot.hpp): every figure has
// labelled axes with units and tick labels, a colour bar for images and a
// legend where there are several curves. Each file is written atomically;
// errors throw IoError naming the file.
#include <string>
#include <vector>

#include "sphdisc/observe/overlays.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/observe/tomography.hpp"

namespace sphdisc::observe {

// What the flux of spectra and maps is measured in: model products are
// fractions of the line flux (per km/s, per (km/s)^2); observed spectra are
// in units of the continuum (F/Fc - 1).
enum class FluxUnit { kLineFraction, kContinuum };

struct PlotText {
  std::string title;  // empty: a title naming the kind of figure
  FluxUnit flux = FluxUnit::kLineFraction;
  bool residual = false;  // signed values: blue-white-red, symmetric about 0
};

// Doppler map, square in velocity: Vx right, Vy up, km/s. The colour scale runs
// from 0 to the 99.5th percentile (negative FBP ripples at the low end; the
// colour bar's arrows mark clipping); residuals run symmetric about 0. Overlays:
// Roche lobe white, ballistic stream cyan, Keplerian velocity along it dashed
// green, the stars as crosses, with a legend in the top-left corner.
void write_map_png(const std::string& path, const DopplerMap& map,
                   const std::vector<OverlayCurve>& overlays, const PlotText& text = {});
// Trailed spectra: velocity right, orbital phase up; each spectrum fills the
// phase band nearest to it (gaps wider than the typical spacing stay blank).
void write_trailed_png(const std::string& path, const TrailedSpectra& s, const PlotText& text = {});
// Line profiles, one coloured curve per phase with a legend, flux as stored.
void write_profiles_png(const std::string& path, const TrailedSpectra& s, const PlotText& text = {});

// The disc itself, like Lanzafame (2003) Fig. 1: XY (top) and XZ (below)
// particle plots at the same scale in the co-rotating frame, origin at the
// primary, lengths in d12, with the secondary's Roche lobe (from `overlays`,
// when given), the time and the particle number.
void write_disc_png(const std::string& path, const Snapshot& snap,
                    const std::vector<OverlayCurve>& overlays);
// Surface (column) density on the orbital plane, log10 g/cm^2: each particle's
// mass spread with the column integral of the 3-D M4 kernel of its smoothing
// length (nearest cell when the snapshot has no smoothing lengths).
void write_column_density_png(const std::string& path, const Snapshot& snap,
                              const std::vector<OverlayCurve>& overlays);

// The column integral of the 3-D M4 kernel, int W(sqrt(R^2 + z^2), h) dz, in
// units of 1/h^2, at R/h = q (0 for q >= 2); it integrates to 1 over the plane.
double m4_column_kernel(double q);
// Sigma on an n x n grid over [-half, half]^2 about (cx, cy), code units
// (mass / length^2), sigma[iy * n + ix].
std::vector<double> column_density(const Snapshot& snap, int n, double cx, double cy, double half);

}  // namespace sphdisc::observe
