// tradeoff.png: error against wall time, both logarithmic, drawn by a small
// rasteriser (the quick-look PNGs' approach: no plotting library at run time).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "sphdisc/error.hpp"
#include "sphdisc/observe/quicklook.hpp"
#include "sphdisc/observe/tradeoff.hpp"
#include "raster.hpp"

namespace sphdisc::observe {
namespace {

using raster::Canvas;
using raster::Rgb;



std::string decade_label(int e) {
  char b[32];
  if (e >= 0 && e <= 4) std::snprintf(b, sizeof b, "%.0f", std::pow(10.0, e));
  else if (e < 0 && e >= -3) std::snprintf(b, sizeof b, "%.*f", -e, std::pow(10.0, e));
  else std::snprintf(b, sizeof b, "1e%d", e);
  return b;
}

}  // namespace

void write_tradeoff_png(const std::string& path, const TradeoffResult& r) {
  const int W = 720, H = 520, ml = 80, mr = 20, mt = 40, mb = 60;
  Canvas c(W, H);
  const Rgb black{0, 0, 0}, grey{200, 200, 200}, blue{31, 119, 180}, orange{255, 127, 14}, purple{148, 103, 189},
      green{44, 160, 44}, red{214, 39, 40};
  // Axis ranges over the finite positive values, padded to whole decades.
  double tmin = 1e300, tmax = 0, emin = 1e300, emax = 0;
  for (const auto& w : r.rows) {
    if (w.wall_s > 0) { tmin = std::min(tmin, w.wall_s); tmax = std::max(tmax, w.wall_s); }
    if (w.error > 0 && std::isfinite(w.error)) { emin = std::min(emin, w.error); emax = std::max(emax, w.error); }
  }
  if (tmax <= 0) { tmin = 1; tmax = 10; }
  if (emax <= 0) { emin = 1e-3; emax = 1; }
  const int tx0 = static_cast<int>(std::floor(std::log10(tmin))), tx1 = std::max(tx0 + 1, static_cast<int>(std::ceil(std::log10(tmax))));
  // One extra decade below the smallest error: the reference (error 0) sits there.
  const int ey0 = static_cast<int>(std::floor(std::log10(emin))) - 1, ey1 = std::max(ey0 + 2, static_cast<int>(std::ceil(std::log10(emax))));
  auto X = [&](double t) { return ml + (std::log10(t) - tx0) / (tx1 - tx0) * (W - ml - mr); };
  auto Y = [&](double e) { return H - mb - (std::log10(e) - ey0) / (ey1 - ey0) * (H - mt - mb); };
  for (int e = tx0; e <= tx1; ++e) {
    c.line(X(std::pow(10.0, e)), mt, X(std::pow(10.0, e)), H - mb, grey);
    const std::string t = decade_label(e);
    c.text(static_cast<int>(X(std::pow(10.0, e))) - 4 * static_cast<int>(t.size()), H - mb + 8, t, black);
  }
  for (int e = ey0; e <= ey1; ++e) {
    c.line(ml, Y(std::pow(10.0, e)), W - mr, Y(std::pow(10.0, e)), grey);
    const std::string t = e == ey0 ? "0" : decade_label(e);
    c.text(ml - 8 - 8 * static_cast<int>(t.size()), static_cast<int>(Y(std::pow(10.0, e))) - 5, t, black);
  }
  c.line(ml, H - mb, W - mr, H - mb, black, 2);
  c.line(ml, mt, ml, H - mb, black, 2);
  c.text(W / 2 - 60, H - 24, "wall time (s)", black);
  c.text(8, 12, "error = max(line l1, 1-map corr, dr/r, dmdot/mdot) vs wall time", black);
  auto Yv = [&](double e) { return e > 0 && std::isfinite(e) ? Y(e) : Y(std::pow(10.0, ey0)); };
  // Pareto front, in order of wall time.
  std::vector<const TradeoffRow*> front;
  for (const auto& w : r.rows)
    if (w.pareto) front.push_back(&w);
  std::sort(front.begin(), front.end(), [](auto* a, auto* b) { return a->wall_s < b->wall_s; });
  for (std::size_t i = 1; i < front.size(); ++i)
    c.line(X(front[i - 1]->wall_s), Yv(front[i - 1]->error), X(front[i]->wall_s), Yv(front[i]->error), green, 2);
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const auto& w = r.rows[i];
    if (!(w.wall_s > 0)) continue;
    const Rgb col = i == 0                                       ? black
                    : w.entry.neighbours > 0                     ? purple
                    : w.entry.kernel == KernelKind::kWendlandC2 ? orange
                                                                 : blue;
    c.disc(X(w.wall_s), Yv(w.error), 5, col);
    // Schemes other than the first are hollow.
    if (w.entry.stepping != kSteppingSchemes.front()) c.disc(X(w.wall_s), Yv(w.error), 2, Rgb{255, 255, 255});
    if (!std::isfinite(w.error)) c.disc(X(w.wall_s), Yv(w.error), 2, red);
  }
  c.text(W - mr - 190, mt + 8, "ref", black);
  c.disc(W - mr - 200, mt + 13, 5, black);
  c.text(W - mr - 190, mt + 24, "m4", blue);
  c.disc(W - mr - 200, mt + 29, 5, blue);
  c.text(W - mr - 190, mt + 40, "wendland c2", orange);
  c.disc(W - mr - 200, mt + 45, 5, orange);
  c.text(W - mr - 190, mt + 56, "pareto front", green);
  c.line(W - mr - 206, mt + 61, W - mr - 194, mt + 61, green, 2);
  c.text(W - mr - 190, mt + 72, "hollow = block steps", black);
  c.disc(W - mr - 200, mt + 77, 5, blue);
  c.disc(W - mr - 200, mt + 77, 2, Rgb{255, 255, 255});
  c.text(W - mr - 190, mt + 88, "adaptive h", purple);
  c.disc(W - mr - 200, mt + 93, 5, purple);
  write_rgb_png(path, c.w, c.h, c.px);
}

}  // namespace sphdisc::observe
