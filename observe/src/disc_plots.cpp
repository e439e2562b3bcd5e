// Pictures of the disc itself: particle plots (Lanzafame 2003 Fig. 1) and the
// column density on the orbital plane.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "sphdisc/observe/plot.hpp"
#include "sphdisc/kernel.hpp"
#include "sphdisc/observe/quicklook.hpp"
#include "sphdisc/roche.hpp"

namespace sphdisc::observe {
namespace {

using plot::Box;
using plot::Figure;

// Half-width of the XY window about the primary: the 99.9th percentile of the
// particles' distance, with 10% margin, and at least L1 plus a margin.
double window_half_width(const Snapshot& snap) {
  std::vector<double> r(snap.size());
  for (std::size_t i = 0; i < snap.size(); ++i) r[i] = std::hypot(snap.x[i], snap.y[i]);
  const double l1 = Binary{snap.q}.l1();
  return std::ceil(std::max(1.1 * plot::quantile(r, 0.999), l1 + 0.1) * 20.0) / 20.0;
}

std::string time_and_count(const Snapshot& snap) {
  char b[96];
  std::snprintf(b, sizeof b, "t = %.3g (%.3g orbits), N = %zu", snap.time,
                snap.time * snap.frame_omega / (2 * M_PI), snap.size());
  return b;
}

// The primary in `star`: red over particles, cyan over the column-density
// image (red is lost in its orange and yellow).
void draw_lobe_and_stars(Figure& f, const std::vector<OverlayCurve>& overlays, plot::Colour lobe,
                         plot::Colour star, bool with_legend) {
  std::vector<plot::LegendEntry> legend;
  for (const auto& o : overlays) {
    if (o.name == "roche_lobe_secondary") {
      f.line(o.x, o.y, lobe, 1.5, true);
      legend.push_back({"secondary's Roche lobe", lobe, plot::LegendEntry::kDashed});
    } else if (o.name == "primary") {
      f.symbols(o.x, o.y, star, "+", 2.0);
      legend.push_back({"primary", star, plot::LegendEntry::kSymbol, "+"});
    }
  }
  if (with_legend) f.legend(legend, "tr");
}

}  // namespace

double m4_column_kernel(double q) {
  // Tabulated once: F(q) = sigma_3 int w(sqrt(q^2 + u^2)) du over the support,
  // Simpson's rule on 400 intervals (error ~1e-9 for this piecewise cubic).
  static const std::array<double, 2001> table = [] {
    std::array<double, 2001> t{};
    for (std::size_t k = 0; k < t.size(); ++k) {
      const double qk = 2.0 * k / (t.size() - 1);
      const double umax = std::sqrt(std::max(0.0, 4.0 - qk * qk));
      const int m = 400;
      double s = 0;
      for (int i = 0; i <= m; ++i) {
        const double u = umax * i / m;
        const double w = M4CubicSpline::w(std::sqrt(qk * qk + u * u));
        s += w * (i == 0 || i == m ? 1 : i % 2 ? 4 : 2);
      }
      t[k] = 2.0 * M4CubicSpline::sigma(3) * s * umax / (3.0 * m);
    }
    return t;
  }();
  if (!(q < 2.0)) return 0.0;
  const double x = std::max(0.0, q) * (table.size() - 1) / 2.0;
  const std::size_t i = std::min(static_cast<std::size_t>(x), table.size() - 2);
  const double f = x - i;
  return table[i] + f * (table[i + 1] - table[i]);
}

std::vector<double> column_density(const Snapshot& snap, int n, double cx, double cy, double half) {
  std::vector<double> sigma(static_cast<std::size_t>(n) * n, 0.0);
  const double dx = 2 * half / n, area = dx * dx;
  const bool have_h = snap.smoothing_length.size() == snap.size();
  std::vector<std::pair<std::size_t, double>> w;
  for (std::size_t p = 0; p < snap.size(); ++p) {
    const double px = snap.x[p] - cx + half, py = snap.y[p] - cy + half;
    const int ix = static_cast<int>(std::floor(px / dx)), iy = static_cast<int>(std::floor(py / dx));
    const double h = have_h ? snap.smoothing_length[p] : 0.0;
    w.clear();
    double total = 0;
    if (h > 0) {
      const int reach = static_cast<int>(std::ceil(2 * h / dx));
      for (int j = std::max(0, iy - reach); j <= std::min(n - 1, iy + reach); ++j)
        for (int i = std::max(0, ix - reach); i <= std::min(n - 1, ix + reach); ++i) {
          const double R = std::hypot((i + 0.5) * dx - px, (j + 0.5) * dx - py);
          const double k = m4_column_kernel(R / h);
          if (k > 0) {
            w.push_back({static_cast<std::size_t>(j) * n + i, k});
            total += k;
          }
        }
    }
    // Each particle's cells share its mass exactly (a kernel narrower than a
    // cell would otherwise lose or double it); a particle whose support holds
    // no cell centre, or that has no h, goes to its own cell.
    if (total > 0) {
      for (const auto& [c, k] : w) sigma[c] += snap.mass[p] * k / (total * area);
    } else if (ix >= 0 && iy >= 0 && ix < n && iy < n) {
      sigma[static_cast<std::size_t>(iy) * n + ix] += snap.mass[p] / area;
    }
  }
  return sigma;
}

void write_disc_png(const std::string& path, const Snapshot& snap,
                    const std::vector<OverlayCurve>& overlays) {
  const double R = window_half_width(snap);
  std::vector<double> az(snap.size());
  for (std::size_t i = 0; i < snap.size(); ++i) az[i] = std::abs(snap.z[i]);
  // XZ at the XY panel's scale: z over the particles' 99.9th percentile, but
  // at least a quarter of the width so the panel stays readable.
  const double zr = std::max(0.25 * R, std::ceil(1.2 * plot::quantile(az, 0.999) * 100.0) / 100.0);
  const int W = 760;
  const double xy_h = 0.76 * W, xz_h = 0.76 * W * zr / R;
  // 70 px for the title, 80 between the panels and 110 below (tick labels and
  // the x label: about five character heights).
  const int H = static_cast<int>(std::lround(xy_h + xz_h + 260));
  Figure f(path, W, H);
  f.page_title("Particles at " + time_and_count(snap));
  const double top = 1.0 - 70.0 / H, gap = 80.0 / H;
  const double y_xy0 = top - xy_h / H, y_xz1 = y_xy0 - gap, y_xz0 = y_xz1 - xz_h / H;
  const plot::Colour ink{20, 20, 60};
  f.panel(Box{0.14, 0.90, y_xy0, top}, -R, R, -R, R, true);
  f.dots(snap.x, snap.y, ink);
  draw_lobe_and_stars(f, overlays, {31, 119, 180}, {214, 39, 40}, true);
  f.axes("x (d#d12#u)", "y (d#d12#u)");
  f.panel(Box{0.14, 0.90, y_xz0, y_xz1}, -R, R, -zr, zr, true);
  f.dots(snap.x, snap.z, ink);
  f.axes("x (d#d12#u)", "z (d#d12#u)");
  f.save();
}

void write_column_density_png(const std::string& path, const Snapshot& snap,
                              const std::vector<OverlayCurve>& overlays) {
  const double R = window_half_width(snap);
  const int n = 300;
  std::vector<double> sigma = column_density(snap, n, 0.0, 0.0, R);
  const double to_cgs = snap.unit_mass_g / (snap.unit_length_cm * snap.unit_length_cm);
  std::vector<double> positive;
  for (double& s : sigma) {
    s = s > 0 ? std::log10(s * to_cgs) : -1e300;  // empty cells: the low end
    if (s > -1e300) positive.push_back(s);
  }
  const double hi = positive.empty() ? 1.0 : std::ceil(plot::quantile(positive, 0.995) * 10) / 10;
  const double lo = hi - 4.0;  // four decades
  // The square panel (0.66 of the width) with 90 px below it for the axis
  // and 70 above for the title: no empty band.
  const int W = 760, H = 660;
  Figure f(path, W, H);
  f.page_title("Column density at " + time_and_count(snap));
  f.panel(Box{0.14, 0.80, 90.0 / H, (90.0 + 0.66 * W) / H}, -R, R, -R, R, true);
  f.image(sigma, n, n, lo, hi, plot::ColourMap::kSequential);
  draw_lobe_and_stars(f, overlays, plot::kWhite, {0, 230, 255}, false);
  f.axes("x (d#d12#u)", "y (d#d12#u)");
  f.colour_bar("log#d10#u #gS (g cm#u-2#d)", lo, hi, plot::ColourMap::kSequential, true,
               !positive.empty() && plot::quantile(positive, 1.0) > hi);
  f.save();
}

}  // namespace sphdisc::observe
