#pragma once
// Quick-look PNGs drawn by a small built-in rasteriser (no plotting library at
// run time): maps in a perceptual colour map with overlays, profiles as curves.
#include <cstdint>
#include <string>
#include <vector>

#include "sphdisc/observe/overlays.hpp"
#include "sphdisc/observe/tomography.hpp"

namespace sphdisc::observe {

// Map with Vy up, Vx to the right; the colour scale runs from 0 to the 99.5th
// percentile (negative FBP ripples show as black). Overlays: Roche lobe white,
// ballistic stream cyan, Keplerian velocity along it green, stars as crosses.
void write_map_png(const std::string& path, const DopplerMap& map,
                   const std::vector<OverlayCurve>& overlays);
// Trailed spectra: velocity to the right, phase up, one row per spectrum.
void write_trailed_png(const std::string& path, const TrailedSpectra& s);
// Profiles, one coloured curve per phase, each normalised to its peak; grey
// vertical lines mark v = 0 and every 500 km/s.
void write_profiles_png(const std::string& path, const TrailedSpectra& s);
// An 8-bit RGB image (rows top to bottom, 3 bytes a pixel) as PNG, written
// atomically; throws IoError naming the file.
void write_rgb_png(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgb);

}  // namespace sphdisc::observe
