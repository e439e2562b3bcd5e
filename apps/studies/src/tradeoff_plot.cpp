// tradeoff.png: error against wall time, both logarithmic, one symbol per run.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sphdisc/observe/plot.hpp"
#include "sphdisc/studies/tradeoff.hpp"

namespace sphdisc::studies {

namespace plot = sphdisc::observe::plot;

void write_tradeoff_png(const std::string& path, const TradeoffResult& r) {
  // Axis ranges over the finite positive values, padded to whole decades.
  double tmin = 1e300, tmax = 0, emin = 1e300, emax = 0;
  for (const auto& w : r.rows) {
    if (w.wall_s > 0) { tmin = std::min(tmin, w.wall_s); tmax = std::max(tmax, w.wall_s); }
    if (w.error > 0 && std::isfinite(w.error)) { emin = std::min(emin, w.error); emax = std::max(emax, w.error); }
  }
  if (tmax <= 0) { tmin = 1; tmax = 10; }
  if (emax <= 0) { emin = 1e-3; emax = 1; }
  const double tx0 = std::floor(std::log10(tmin)), tx1 = std::max(tx0 + 1, std::ceil(std::log10(tmax)));
  // One extra decade below the smallest error: the reference (error 0) and
  // runs whose error is not finite are drawn on the bottom edge.
  const double ey0 = std::floor(std::log10(emin)) - 1, ey1 = std::max(ey0 + 2, std::ceil(std::log10(emax)));
  auto Y = [&](double e) { return e > 0 && std::isfinite(e) ? std::log10(e) : ey0; };

  const plot::Colour ref = plot::kBlack, m4{31, 119, 180}, wendland{255, 127, 14}, adaptive{148, 103, 189},
                     front_c{44, 160, 44}, bad{214, 39, 40};
  plot::Figure f(path, 860, 620);
  char title[160];
  std::snprintf(title, sizeof title, "Speed against accuracy: %zu runs to t = %g, %d thread%s",
                r.rows.size(), r.end_time, r.threads, r.threads == 1 ? "" : "s");
  f.page_title(title);
  f.panel(plot::Box{0.12, 0.96, 0.13, 0.90}, tx0, tx1, ey0, ey1, false, true, true);
  f.axes("simulation wall time (s)", "error: max(L1, 1 - corr., |Δr/r|, |ΔṀ/Ṁ|)", "", true);
  // Pareto front, in order of wall time.
  std::vector<const TradeoffRow*> front;
  for (const auto& w : r.rows)
    if (w.pareto && w.wall_s > 0) front.push_back(&w);
  std::sort(front.begin(), front.end(), [](auto* a, auto* b) { return a->wall_s < b->wall_s; });
  std::vector<double> fx, fy;
  for (const auto* w : front) {
    fx.push_back(std::log10(w->wall_s));
    fy.push_back(Y(w->error));
  }
  f.line(fx, fy, front_c, 2.0);
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const auto& w = r.rows[i];
    if (!(w.wall_s > 0)) continue;
    const plot::Colour c = i == 0                                       ? ref
                           : w.entry.neighbours > 0                     ? adaptive
                           : w.entry.kernel == KernelKind::kWendlandC2 ? wendland
                                                                        : m4;
    // Schemes other than the first (global steps) hollow.
    const bool hollow = w.entry.stepping != kSteppingSchemes.front();
    const std::vector<double> x{std::log10(w.wall_s)}, y{Y(w.error)};
    f.symbols(x, y, std::isfinite(w.error) ? c : bad, hollow ? "○" : "●", 1.3);
  }
  using E = plot::LegendEntry;
  f.legend({{"reference (error 0, on the bottom edge)", ref, E::kSymbol, "●"},
            {"M4 kernel", m4, E::kSymbol, "●"},
            {"Wendland C2 kernel", wendland, E::kSymbol, "●"},
            {"adaptive h", adaptive, E::kSymbol, "●"},
            {"filled: global steps, hollow: block steps", m4, E::kSymbol, "○"},
            {"error not finite", bad, E::kSymbol, "●"},
            {"Pareto front", front_c}},
           "bl");
  f.save();
}

}  // namespace sphdisc::studies
