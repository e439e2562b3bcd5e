#include "sphdisc/observe/quicklook.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>

#include "sphdisc/observe/plot.hpp"

namespace sphdisc::observe {
namespace {

using plot::Box;
using plot::ColourMap;
using plot::Figure;

const char* kVelocityUnit = "(km s#u-1#d)";

// The colour range of an image: [0, 99.5th percentile of the positive values],
// or symmetric about 0 over the 99.5th percentile of |v| for residuals.
struct Scale {
  double lo, hi;
  bool clipped_low, clipped_high;
};
Scale colour_scale(const std::vector<double>& v, bool residual) {
  Scale s{0, 1, false, false};
  std::vector<double> pos;
  double vmin = 0, vmax = 0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    vmin = std::min(vmin, x);
    vmax = std::max(vmax, x);
    if (residual ? x != 0 : x > 0) pos.push_back(std::abs(x));
  }
  const double top = pos.empty() ? 1.0 : plot::quantile(pos, 0.995);
  if (residual) {
    s = {-top, top, vmin < -top, vmax > top};
  } else {
    s = {0, top, vmin < 0, vmax > top};
  }
  return s;
}

// "flux density (10^-6 x line flux per (km/s)^2)" and its scale, for maps
// (per_area) or spectra.
std::string flux_label(const PlotText& t, bool per_area, double scale) {
  std::string q = t.residual ? "residual" : "flux density";
  std::string unit;
  if (t.flux == FluxUnit::kContinuum)
    unit = per_area ? "(F/F#dc#u - 1) per km s#u-1#d" : "F/F#dc#u - 1";
  else
    unit = per_area ? "line flux per (km s#u-1#d)#u2#d" : "line flux per km s#u-1#d";
  const std::string f = plot::decade_label(scale);
  return q + " (" + (f.empty() ? "" : f + "× ") + unit + ")";
}

std::vector<double> scaled(const std::vector<double>& v, double s) {
  std::vector<double> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i] / s;
  return out;
}

}  // namespace

void write_map_png(const std::string& path, const DopplerMap& map,
                   const std::vector<OverlayCurve>& overlays, const PlotText& text) {
  const int n = map.grid.n;
  const double vm = map.grid.v_max_kms;
  Scale sc = colour_scale(map.image, text.residual);
  const double unit = plot::decade_scale(sc.hi);
  // A square panel of 0.64 x 760 px, room right of it for the colour bar and
  // below it for the tick labels and the axis label (about five character
  // heights, 90 px).
  const int W = 760, H = 640;
  Figure f(path, W, H);
  f.page_title(text.title.empty() ? "Doppler map" : text.title);
  const double side = 0.64 * W / H, y0 = 90.0 / H;
  // Narrower (and square, centred in its area) where 5-character tick labels
  // need more room left of it.
  f.panel(Box{std::max(0.13, f.left_room(-vm, vm)), 0.77, y0, y0 + side}, -vm, vm, -vm, vm, true);
  f.image(scaled(map.image, unit), n, n, sc.lo / unit, sc.hi / unit,
          text.residual ? ColourMap::kDiverging : ColourMap::kSequential);
  plot::doppler_overlays(f, overlays);
  f.axes(std::string("V#dx#u ") + kVelocityUnit, std::string("V#dy#u ") + kVelocityUnit);
  f.colour_bar(flux_label(text, true, unit), sc.lo / unit, sc.hi / unit,
               text.residual ? ColourMap::kDiverging : ColourMap::kSequential, sc.clipped_low,
               sc.clipped_high);
  f.save();
}

void write_trailed_png(const std::string& path, const TrailedSpectra& s, const PlotText& text) {
  const int nv = s.velocity.n, np = static_cast<int>(s.phases.size());
  std::vector<int> order(np);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return s.phases[a] < s.phases[b]; });
  // Typical spacing: the median gap between successive phases.
  std::vector<double> gaps;
  for (int i = 1; i < np; ++i) gaps.push_back(s.phases[order[i]] - s.phases[order[i - 1]]);
  double d = gaps.empty() ? 0.02 : plot::quantile(gaps, 0.5);
  if (!(d > 0)) d = 0.02;
  const double p0 = np ? s.phases[order.front()] - 0.5 * d : 0.0;
  const double p1 = np ? s.phases[order.back()] + 0.5 * d : 1.0;
  // Rows on a uniform phase grid, each the nearest spectrum when that is
  // within the typical spacing (no spectrum is stretched over a gap).
  const int rows = std::clamp(static_cast<int>(std::ceil((p1 - p0) / d * 8)), 1, 2000);
  std::vector<double> img(static_cast<std::size_t>(rows) * nv, std::nan(""));
  for (int r = 0; r < rows; ++r) {
    const double ph = p0 + (r + 0.5) * (p1 - p0) / rows;
    int best = -1;
    double bd = 1e300;
    for (int k = 0; k < np; ++k)
      if (std::abs(s.phases[k] - ph) < bd) {
        bd = std::abs(s.phases[k] - ph);
        best = k;
      }
    if (best < 0 || bd > d) continue;
    for (int j = 0; j < nv; ++j) img[static_cast<std::size_t>(r) * nv + j] = s.at(best, j);
  }
  Scale sc = colour_scale(s.flux, text.residual);
  if (!text.residual) {
    // Spectra on a continuum or a floor: start the scale at the data's low end.
    const double floor = plot::quantile(s.flux, 0.005);
    if (floor > 0 && floor < sc.hi) sc = {floor, sc.hi, true, sc.clipped_high};
  }
  const double unit = plot::decade_scale(sc.hi);
  Figure f(path, 760, 760);
  f.page_title(text.title.empty() ? "Trailed spectra" : text.title);
  f.panel(Box{0.14, 0.80, 0.12, 0.91}, s.velocity.lower_edge(0), s.velocity.lower_edge(nv), p0, p1);
  f.image(scaled(img, unit), nv, rows, sc.lo / unit, sc.hi / unit,
          text.residual ? ColourMap::kDiverging : ColourMap::kSequential);
  f.axes(std::string("radial velocity ") + kVelocityUnit, "orbital phase (cycles)");
  f.colour_bar(flux_label(text, false, unit), sc.lo / unit, sc.hi / unit,
               text.residual ? ColourMap::kDiverging : ColourMap::kSequential, sc.clipped_low,
               sc.clipped_high);
  f.save();
}

void write_profiles_png(const std::string& path, const TrailedSpectra& s, const PlotText& text) {
  const int nv = s.velocity.n;
  double top = 0, bottom = 0;
  for (double v : s.flux)
    if (std::isfinite(v)) {
      top = std::max(top, v);
      bottom = std::min(bottom, v);
    }
  if (!(top > bottom)) top = bottom + 1;
  const double unit = plot::decade_scale(top);
  Figure f(path, 860, 580);
  f.page_title(text.title.empty() ? "Line profiles" : text.title);
  f.panel(Box{0.12, 0.96, 0.13, 0.90}, s.velocity.lower_edge(0), s.velocity.lower_edge(nv),
          bottom / unit, 1.08 * top / unit);
  f.axes(std::string("radial velocity ") + kVelocityUnit, flux_label(text, false, unit), "", true);
  std::vector<double> v(nv);
  for (int j = 0; j < nv; ++j) v[j] = s.velocity.centre(j);
  std::vector<plot::LegendEntry> legend;
  for (std::size_t k = 0; k < s.phases.size(); ++k) {
    std::vector<double> y(nv);
    for (int j = 0; j < nv; ++j) y[j] = s.at(k, j) / unit;
    f.line(v, y, plot::series_colour(k), 2.0);
    char t[48];
    std::snprintf(t, sizeof t, "phase %.3g", s.phases[k]);
    if (k < 12) legend.push_back({t, plot::series_colour(k)});
  }
  if (s.phases.size() > 12) legend.push_back({"(first 12 of " + std::to_string(s.phases.size()) + ")", plot::kWhite});
  f.legend(legend, "tr");
  f.save();
}

}  // namespace sphdisc::observe
