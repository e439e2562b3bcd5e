// Lanzafame (2003) Figs. 1-9 side by side for the two models, from the files of
// sphdisc structure and observe (paper_figures.hpp, docs/paper.md).
#include "sphdisc/observe/paper_figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "sphdisc/observe/plot.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"
#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/structure.hpp"

namespace sphdisc::observe {
namespace {
namespace fs = std::filesystem;
using plot::Box;
using plot::Colour;
using plot::Figure;
using plot::LegendEntry;
using plot::kBlack;

const char* kVel = "(km s#u-1#d)";

// One column of a CSV as numbers.
std::vector<double> column(const CsvTable& t, const std::string& name) {
  const std::size_t c = t.require(name);
  std::vector<double> v(t.rows.size());
  for (std::size_t i = 0; i < t.rows.size(); ++i) v[i] = t.number(i, c);
  return v;
}

struct Model {
  std::string name;
  std::map<std::string, double> summary;
  // particles.csv
  std::vector<std::string> cls;
  std::vector<double> x, y, z, r_xy, phi_deg, mach_r, mach_t, j, temperature;
  // fits.csv: log10 J = a + b log10 r
  double j_slope = NAN, j_intercept = NAN, t_slope = NAN, t_intercept = NAN;
  CsvTable transport;
  AccretionHistory accretion;
  CsvTable profiles;  // line_profiles.csv
  DopplerMap map;
  std::vector<OverlayCurve> overlays;

  double value(const std::string& k) const {
    const auto it = summary.find(k);
    return it == summary.end() ? NAN : it->second;
  }
  std::string heading() const {
    char b[128];
    std::snprintf(b, sizeof b, "%s: t = %.3g, N = %.0f", name.c_str(), value("time"), value("n_total"));
    return b;
  }
};

Model load(const std::string& dir, const std::string& name) {
  Model m;
  m.name = name;
  const fs::path d(dir);
  if (!fs::is_directory(d)) throw InputError(dir + ": not a directory (expected a model's result directory: "
                                                   "structure/, observe/, diagnostics.csv)");
  const auto s = (d / "structure").string(), o = (d / "observe").string();
  {
    const CsvTable t = read_csv(s + "/summary.csv", "summary.csv of sphdisc structure");
    const std::size_t k = t.require("key"), v = t.require("value");
    for (std::size_t i = 0; i < t.rows.size(); ++i) m.summary[t.rows[i].at(k)] = t.number(i, v);
  }
  {
    const CsvTable t = read_csv(s + "/particles.csv", "particles.csv of sphdisc structure (run it without "
                                                      "--no-particle-files)");
    const std::size_t c = t.require("class");
    for (const auto& row : t.rows) m.cls.push_back(row.at(c));
    m.x = column(t, "x");
    m.y = column(t, "y");
    m.z = column(t, "z");
    m.r_xy = column(t, "r_xy");
    m.phi_deg = column(t, "phi_deg");
    m.mach_r = column(t, "M_r");
    m.mach_t = column(t, "M_t");
    m.j = column(t, "J");
    m.temperature = column(t, "temperature_K");
  }
  {
    const CsvTable t = read_csv(s + "/fits.csv", "fits.csv of sphdisc structure");
    const std::size_t q = t.require("quantity"), b = t.require("slope"), a = t.require("intercept");
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
      if (t.rows[i].at(q) == "log10_J_vs_log10_r_xy") {
        m.j_slope = t.number(i, b);
        m.j_intercept = t.number(i, a);
      } else if (t.rows[i].at(q) == "log10_T_vs_log10_r_xy") {
        m.t_slope = t.number(i, b);
        m.t_intercept = t.number(i, a);
      }
    }
  }
  m.transport = read_csv(s + "/transport.csv", "transport.csv of sphdisc structure");
  m.accretion = read_diagnostics((d / "diagnostics.csv").string());
  m.profiles = read_csv(o + "/line_profiles.csv", "line_profiles.csv of sphdisc observe");
  m.map = read_doppler_map_fits(o + "/doppler_map_fbp.fits");
  {
    const CsvTable t = read_csv(o + "/overlays.csv", "overlays.csv of sphdisc observe");
    const std::size_t c = t.require("curve");
    const auto vx = column(t, "vx_kms"), vy = column(t, "vy_kms"), x = column(t, "x"), y = column(t, "y");
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
      if (m.overlays.empty() || m.overlays.back().name != t.rows[i].at(c)) m.overlays.push_back({t.rows[i].at(c)});
      auto& oc = m.overlays.back();
      oc.vx.push_back(vx[i]);
      oc.vy.push_back(vy[i]);
      oc.x.push_back(x[i]);
      oc.y.push_back(y[i]);
    }
  }
  return m;
}

const Colour kInk{20, 20, 60}, kRed{214, 39, 40};

void lobe(Figure& f, const Model& m) {
  for (const auto& o : m.overlays) {
    if (o.name == "roche_lobe_secondary") f.line(o.x, o.y, {31, 119, 180}, 1.5, true);
    if (o.name == "primary") f.symbols(o.x, o.y, kRed, "+", 2.0);
  }
}

// Half-width of the XY window: both models' 99.9th percentile of r_xy, 10% margin, to 0.05.
double xy_window(const Model& a, const Model& b) {
  std::vector<double> r = a.r_xy;
  r.insert(r.end(), b.r_xy.begin(), b.r_xy.end());
  return std::ceil(1.1 * plot::quantile(r, 0.999) * 20.0) / 20.0;
}
double z_window(const Model& a, const Model& b, double R) {
  std::vector<double> z;
  for (const auto* m : {&a, &b})
    for (double v : m->z) z.push_back(std::abs(v));
  return std::max(0.1 * R, std::ceil(1.2 * plot::quantile(z, 0.999) * 100.0) / 100.0);
}

template <class Pred>
void select(const Model& m, Pred keep, std::vector<double>& u, std::vector<double>& v,
            const std::vector<double>& from_u, const std::vector<double>& from_v) {
  u.clear();
  v.clear();
  for (std::size_t i = 0; i < from_u.size(); ++i)
    if (keep(i)) {
      u.push_back(from_u[i]);
      v.push_back(from_v[i]);
    }
  (void)m;
}

std::string count_text(std::size_t n) {
  char b[48];
  std::snprintf(b, sizeof b, "N = %zu", n);
  return b;
}

// Figs. 1 and 2: XY (and for Fig. 1 XZ) particle plots, inviscid left.
void particles_figure(const std::string& path, const Model& a, const Model& b, bool supersonic_only) {
  const double R = xy_window(a, b), zr = z_window(a, b, R);
  const int W = 1200;
  const double col = 0.36 * W;  // a panel's width in px
  // XZ on a stretched vertical scale: the disc is ~10 times thinner than wide.
  const double xy_h = col, xz_h = supersonic_only ? 0 : 240.0;
  const int H = static_cast<int>(std::lround(xy_h + xz_h + (supersonic_only ? 230 : 390)));
  Figure f(path, W, H);
  f.page_title(supersonic_only ? "Fig. 2: supersonic radial flux, |M#dr#u| > 1" : "Fig. 1: XY and XZ particle plots");
  const double top = 1.0 - 120.0 / H;
  int k = 0;
  for (const Model* m : {&a, &b}) {
    // The left column clear of the page edge for the 5-character z tick labels.
    const double x0 = k == 0 ? std::max({0.10, f.left_room(-R, R), f.left_room(-zr, zr)}) : 0.60, x1 = x0 + col / W;
    std::vector<double> u, v;
    auto keep = [&](std::size_t i) { return !supersonic_only || std::abs(m->mach_r[i]) > 1; };
    select(*m, keep, u, v, m->x, m->y);
    const std::size_t n = u.size();
    f.panel(Box{x0, x1, top - xy_h / H, top}, -R, R, -R, R, true);
    f.dots(u, v, supersonic_only ? kRed : kInk);
    lobe(f, *m);
    f.axes("x (d#d12#u)", "y (d#d12#u)",
           supersonic_only ? m->name + ": " + count_text(n) + " of " + m->heading().substr(m->name.size() + 2)
                           : m->heading());
    if (!supersonic_only) {
      const double y1 = top - xy_h / H - 150.0 / H;
      select(*m, keep, u, v, m->x, m->z);
      f.panel(Box{x0, x1, y1 - xz_h / H, y1}, -R, R, -zr, zr, false);
      f.dots(u, v, kInk);
      f.axes("x (d#d12#u)", "z (d#d12#u)", "XZ (z stretched)");
    }
    ++k;
  }
  f.save();
}

// Fig. 3: the four subsonic |M_r| bands of one model, 2 x 2.
void mach_bands_figure(const std::string& path, const Model& m, double R) {
  const int W = 1000, H = 1100;
  Figure f(path, W, H);
  f.page_title("Fig. 3: subsonic radial Mach bands, " + m.heading());
  const double lo[4] = {0, 0.25, 0.5, 0.75}, hi[4] = {0.25, 0.5, 0.75, 1.0};
  for (int p = 0; p < 4; ++p) {
    std::vector<double> u, v;
    select(m, [&](std::size_t i) {
      const double a = std::abs(m.mach_r[i]);
      return a >= lo[p] && (p == 3 ? a <= hi[p] : a < hi[p]);
    }, u, v, m.x, m.y);
    const double x0 = p % 2 == 0 ? 0.11 : 0.61, y1 = p < 2 ? 0.89 : 0.44;
    f.panel(Box{x0, x0 + 0.35, y1 - 0.35 * W / H, y1}, -R, R, -R, R, true);
    f.dots(u, v, kInk);
    lobe(f, m);
    char t[96];
    std::snprintf(t, sizeof t, "%.2f <= |M#dr#u| %s %.2f, N = %zu", lo[p], p == 3 ? "<=" : "<", hi[p],
                  u.size());
    f.axes("x (d#d12#u)", "y (d#d12#u)", t);
  }
  f.save();
}

// Fig. 4: r_xy-Z of all particles (top) and of the supersonic ones (bottom),
// with the latitude containing 90% of the disc mass dashed.
void rxy_z_figure(const std::string& path, const Model& a, const Model& b) {
  const double R = xy_window(a, b), zr = z_window(a, b, R);
  // In pixels: the page title, each row's title above its panel and the tick
  // and axis labels below it, each clear of the next (the bottom row's title
  // below the top row's r_xy label with its subscript).
  const int W = 1200, H = 1000;
  const double panel_px = 290, top_px = 140, gap_px = 175;
  Figure f(path, W, H);
  f.page_title("Fig. 4: r#dxy#u-Z, all particles (top) and |M#dr#u| > 1 (bottom)");
  int k = 0;
  for (const Model* m : {&a, &b}) {
    const double x0 = k == 0 ? std::max(0.10, f.left_room(-zr, zr)) : 0.60, x1 = x0 + 0.36;
    for (int row = 0; row < 2; ++row) {
      std::vector<double> u, v;
      select(*m, [&](std::size_t i) { return row == 0 || std::abs(m->mach_r[i]) > 1; }, u, v, m->r_xy, m->z);
      const double y1 = 1.0 - (top_px + row * (panel_px + gap_px)) / H;
      f.panel(Box{x0, x1, y1 - panel_px / H, y1}, 0, R, -zr, zr, false);
      f.dots(u, v, row == 0 ? kInk : kRed);
      const double th = m->value("latitude_quantile_deg") * M_PI / 180;
      if (std::isfinite(th))
        for (double s : {1.0, -1.0}) f.line({0, R}, {0, s * R * std::tan(th)}, {44, 160, 44}, 1.5, true);
      std::string title = row == 0 ? m->heading() : m->name + ": |M#dr#u| > 1, " + count_text(u.size());
      f.axes("r#dxy#u (d#d12#u)", "z (d#d12#u)", title);
      if (row == 0) {
        char t[96];
        std::snprintf(t, sizeof t, "90%% of disc mass, 2#gh = %.1f#(2218)", m->value("opening_angle_deg"));
        f.legend({LegendEntry(t, {44, 160, 44}, LegendEntry::kDashed)}, "tr");
      }
    }
    ++k;
  }
  f.save();
}

// Fig. 5: log J and log T against log r_xy of the disc particles, with the
// least-squares lines and J of circular Keplerian orbits.
void j_t_figure(const std::string& path, const Model& a, const Model& b) {
  const int W = 1200, H = 900;
  Figure f(path, W, H);
  f.page_title("Fig. 5: angular momentum and temperature of the disc particles");
  // Common log ranges.
  std::vector<double> lr, lj, lt;
  for (const Model* m : {&a, &b})
    for (std::size_t i = 0; i < m->cls.size(); ++i)
      if (m->cls[i] == "disc" && m->r_xy[i] > 0 && m->j[i] > 0 && m->temperature[i] > 0) {
        lr.push_back(std::log10(m->r_xy[i]));
        lj.push_back(std::log10(m->j[i]));
        lt.push_back(std::log10(m->temperature[i]));
      }
  auto range = [](const std::vector<double>& v, double pad) {
    return std::pair{std::floor((plot::quantile(v, 0.001) - pad) * 10) / 10,
                     std::ceil((plot::quantile(v, 0.999) + pad) * 10) / 10};
  };
  const auto [r0, r1] = range(lr, 0.02);
  const auto [j0, j1] = range(lj, 0.02);
  const auto [t0, t1] = range(lt, 0.02);
  int k = 0;
  for (const Model* m : {&a, &b}) {
    std::vector<double> u, vj, vt;
    for (std::size_t i = 0; i < m->cls.size(); ++i)
      if (m->cls[i] == "disc" && m->r_xy[i] > 0 && m->j[i] > 0 && m->temperature[i] > 0) {
        u.push_back(std::log10(m->r_xy[i]));
        vj.push_back(std::log10(m->j[i]));
        vt.push_back(std::log10(m->temperature[i]));
      }
    const double x0 = k == 0 ? 0.10 : 0.60, x1 = x0 + 0.36;
    const double m1 = 1.0 / (1.0 + m->value("q"));
    f.panel(Box{x0, x1, 0.58, 0.87}, r0, r1, j0, j1, false, true, true);
    f.dots(u, vj, kInk);
    f.line({r0, r1}, {m->j_intercept + m->j_slope * r0, m->j_intercept + m->j_slope * r1}, kRed, 2.0);
    f.line({r0, r1}, {0.5 * (std::log10(m1) + r0), 0.5 * (std::log10(m1) + r1)}, {44, 160, 44}, 1.5, true);
    char t[80];
    std::snprintf(t, sizeof t, "fit: J ~ r#u%.3f#d", m->j_slope);
    f.legend({LegendEntry(t, kRed), LegendEntry("Keplerian, J = (M#d1#u r)#u1/2#d", {44, 160, 44},
                                                LegendEntry::kDashed)},
             "br");
    f.axes("r#dxy#u (d#d12#u)", "J (d#d12#u v#d0#u)", m->heading() + ", disc");
    f.panel(Box{x0, x1, 0.14, 0.43}, r0, r1, t0, t1, false, true, true);
    f.dots(u, vt, kInk);
    f.line({r0, r1}, {m->t_intercept + m->t_slope * r0, m->t_intercept + m->t_slope * r1}, kRed, 2.0);
    std::snprintf(t, sizeof t, "fit: T ~ r#u%.3f#d", m->t_slope);
    f.legend({LegendEntry(t, kRed)}, "tr");
    f.axes("r#dxy#u (d#d12#u)", "T (K)");
    ++k;
  }
  f.save();
}

// Fig. 6: accretion rate against time, both models in one panel.
void accretion_figure(const std::string& path, const Model& a, const Model& b) {
  const int W = 900, H = 620;
  Figure f(path, W, H);
  f.page_title("Fig. 6: accretion rate");
  double tmax = 0, rmax = 0;
  for (const Model* m : {&a, &b}) {
    if (!m->accretion.time.empty()) tmax = std::max(tmax, m->accretion.time.back());
    for (double r : m->accretion.accretion_rate) rmax = std::max(rmax, r);
  }
  f.panel(Box{0.11, 0.95, 0.13, 0.88}, 0, std::max(tmax, 1.0), 0, std::max(1.0, 1.05 * rmax));
  std::vector<LegendEntry> legend;
  int k = 0;
  for (const Model* m : {&a, &b}) {
    f.line(m->accretion.time, m->accretion.accretion_rate, plot::series_colour(k), 1.2);
    // The mean over each orbital period ending at t (the rate counts whole particles).
    std::vector<double> tt, mean;
    const auto& h = m->accretion;
    double s = 0;
    std::size_t lo = 0;
    for (std::size_t i = 0; i < h.time.size(); ++i) {
      s += h.accretion_rate[i];
      while (h.time[lo] < h.time[i] - 2 * M_PI) s -= h.accretion_rate[lo++];
      if (h.time[i] >= 2 * M_PI) {
        tt.push_back(h.time[i]);
        mean.push_back(s / (i - lo + 1));
      }
    }
    f.line(tt, mean, plot::series_colour(k), 3.0, true);
    legend.push_back({m->name, plot::series_colour(k)});
    legend.push_back({m->name + ", mean over the last orbit", plot::series_colour(k), LegendEntry::kDashed});
    ++k;
  }
  f.legend(legend, "tl");
  f.axes("t (d#d12#u / v#d0#u; orbital period 2#gp)", "accretion rate (particles per unit time)", "", true);
  f.save();
}

// Fig. 7: the line at the three phases of the paper.
void line_figure(const std::string& path, const Model& a, const Model& b) {
  const int W = 1200, H = 620;
  Figure f(path, W, H);
  f.page_title("Fig. 7: emission line at three orbital phases");
  int k = 0;
  for (const Model* m : {&a, &b}) {
    const auto& t = m->profiles;
    const auto v = column(t, "velocity_kms");
    double fmax = 0;
    std::vector<std::pair<std::string, std::vector<double>>> curves;
    for (const auto& h : t.header)
      if (h.rfind("phase_", 0) == 0) {
        curves.emplace_back(h.substr(6), column(t, h));
        for (double x : curves.back().second) fmax = std::max(fmax, x);
      }
    const double scale = plot::decade_scale(fmax);
    const double x0 = k == 0 ? std::max(0.10, f.left_room(0, 1.3 * fmax / scale)) : 0.60;
    f.panel(Box{x0, x0 + 0.36, 0.16, 0.80}, v.front(), v.back(), 0, 1.3 * fmax / scale);
    std::vector<LegendEntry> legend;
    int c = 0;
    for (auto& [phase, flux] : curves) {
      for (double& x : flux) x /= scale;
      const double ph = std::stod(phase);
      const char* what = std::abs(ph - 0.5) < 1e-6    ? " (superior conjunction)"
                         : std::abs(ph - 0.25) < 1e-6 ? " (first quadrature)"
                         : std::abs(ph - 0.75) < 1e-6 ? " (second quadrature)"
                                                      : "";
      f.line(v, flux, plot::series_colour(c), 2.0, c > 0);
      legend.push_back({"phase " + phase + what, plot::series_colour(c), c > 0 ? LegendEntry::kDashed : LegendEntry::kLine});
      ++c;
    }
    f.legend(legend, "tr");
    f.axes(std::string("v#dr#u ") + kVel, "flux (" + plot::decade_label(scale) + "line flux per km s#u-1#d)",
           m->heading());
    ++k;
  }
  f.save();
}

// Fig. 8: back-projected Doppler tomograms with the Roche lobe and stream.
void tomogram_figure(const std::string& path, const Model& a, const Model& b) {
  const int W = 1300, H = 660;
  Figure f(path, W, H);
  f.page_title("Fig. 8: Doppler tomograms (filtered back-projection of 50 spectra)");
  int k = 0;
  for (const Model* m : {&a, &b}) {
    // Velocities in 10^3 km/s: in km/s the x tick labels (-2000, -1000) run
    // into one another at this panel width.
    const auto& g = m->map.grid;
    const double vm = g.v_max_kms / 1e3;
    std::vector<OverlayCurve> overlays = m->overlays;
    for (auto& o : overlays) {
      for (double& v : o.vx) v /= 1e3;
      for (double& v : o.vy) v /= 1e3;
    }
    const double hi0 = plot::quantile(m->map.image, 0.995);
    const double unit = plot::decade_scale(hi0);
    std::vector<double> img = m->map.image;
    for (double& x : img) x /= unit;
    const double hi = hi0 / unit, lo = 0;
    // The right map's y label clear of the left map's colour-bar label.
    const double x0 = k == 0 ? std::max(0.08, f.left_room(-vm, vm)) : 0.595;
    f.panel(Box{x0, x0 + 0.28, 0.15, 0.15 + 0.28 * W / H}, -vm, vm, -vm, vm, true);
    f.image(img, g.n, g.n, lo, hi, plot::ColourMap::kSequential);
    plot::doppler_overlays(f, overlays);
    f.axes("V#dx#u (10#u3#d km s#u-1#d)", "V#dy#u (10#u3#d km s#u-1#d)", m->heading());
    f.colour_bar("flux (" + plot::decade_label(unit) + "per (km s#u-1#d)#u2#d)", lo, hi,
                 plot::ColourMap::kSequential, plot::quantile(m->map.image, 0.0) < 0,
                 plot::quantile(m->map.image, 1.0) > hi0);
    ++k;
  }
  f.save();
}

// Fig. 9: M_t against azimuth in six shells of 0.05 (bottom: r <= 0.05).
void shells_figure(const std::string& path, const Model& a, const Model& b) {
  // In pixels: the gap between panels clear of the x tick labels of the one
  // above; each shell's label in a band above its points (inside the points
  // it hid them, and PLplot's type grows with the page).
  const int W = 1200, H = 1500, shells = 6;
  const double top_px = 130, panel_px = 150, gap_px = 75;
  Figure f(path, W, H);
  f.page_title("Fig. 9: tangential Mach number against azimuth in six radial shells");
  // Up to the 99.5th percentile of both discs (a few particles fly out of range).
  std::vector<double> mt;
  for (const Model* m : {&a, &b})
    for (std::size_t i = 0; i < m->cls.size(); ++i)
      if (m->cls[i] == "disc" && m->r_xy[i] <= 0.3) mt.push_back(m->mach_t[i]);
  const double mt_max = std::max(5.0, std::ceil(plot::quantile(mt, 0.995) / 5) * 5);
  int k = 0;
  for (const Model* m : {&a, &b}) {
    const double x0 = k == 0 ? std::max(0.10, f.left_room(0, 1.3 * mt_max)) : 0.62;
    for (int s = 0; s < shells; ++s) {
      const double rlo = 0.05 * s, rhi = 0.05 * (s + 1);
      std::vector<double> u, v;
      select(*m, [&](std::size_t i) {
        return m->cls[i] == "disc" && m->r_xy[i] >= rlo && (s == shells - 1 ? m->r_xy[i] <= rhi : m->r_xy[i] < rhi);
      }, u, v, m->phi_deg, m->mach_t);
      // The outermost shell on top, as in the paper.
      const double y1 = 1.0 - (top_px + (shells - 1 - s) * (panel_px + gap_px)) / H;
      f.panel(Box{x0, x0 + 0.34, y1 - panel_px / H, y1}, 0, 360, 0, 1.3 * mt_max);
      f.dots(u, v, kInk);
      char t[96];
      std::snprintf(t, sizeof t, "r#dxy#u = %.2f-%.2f, N = %zu", rlo, rhi, u.size());
      f.text(6, 1.08 * mt_max, t, kBlack, 0.75);
      f.axes(s == 0 ? "azimuth #gf (deg, from the secondary's direction)" : "", "M#dt#u",
             s == shells - 1 ? m->heading() + ", disc" : "");
    }
    ++k;
  }
  f.save();
}

// Transport: effective alpha_ss by radius (torque balance, steady, Reynolds,
// artificial viscosity's continuum estimate) and the m = 2 amplitude.
void transport_figure(const std::string& path, const Model& a, const Model& b) {
  const int W = 1200, H = 900;
  Figure f(path, W, H);
  f.page_title("Effective #ga#dss#u and m = 2 amplitude by radius (disc particles)");
  int k = 0;
  for (const Model* m : {&a, &b}) {
    const auto& t = m->transport;
    const auto rc = column(t, "r_c"), count = column(t, "count");
    const double blo = m->value("bulk_r_lo"), bhi = m->value("bulk_r_hi");
    const double x0 = k == 0 ? 0.10 : 0.60;
    const char* names[] = {"alpha_eff", "alpha_steady", "alpha_reynolds", "alpha_av_estimate"};
    const char* labels[] = {"torque balance", "steady, mean accretion rate", "Reynolds stress",
                            "AV, continuum estimate"};
    double amax = 0;
    std::vector<std::vector<double>> cols;
    for (const char* n : names) {
      cols.push_back(column(t, n));
      for (std::size_t i = 0; i < rc.size(); ++i)
        if (count[i] >= 30 && std::isfinite(cols.back()[i])) amax = std::max(amax, std::abs(cols.back()[i]));
    }
    amax = std::min(std::max(amax, 0.05), 5.0);
    const double rmax = std::ceil(1.05 * bhi * 1.3 * 20) / 20;
    f.panel(Box{x0, x0 + 0.36, 0.58, 0.87}, 0, rmax, -0.25 * amax, 1.9 * amax);
    std::vector<LegendEntry> legend;
    for (std::size_t c = 0; c < cols.size(); ++c) {
      std::vector<double> u, v;
      for (std::size_t i = 0; i < rc.size(); ++i)
        if (count[i] >= 30 && std::isfinite(cols[c][i])) {
          u.push_back(rc[i]);
          v.push_back(std::clamp(cols[c][i], -0.25 * amax, 1.9 * amax));
        }
      f.line(u, v, plot::series_colour(c), 2.0, c == 3);
      legend.push_back({labels[c], plot::series_colour(c), c == 3 ? LegendEntry::kDashed : LegendEntry::kLine});
    }
    const double declared = m->value("alpha_ss");
    if (declared > 0) {
      f.line({0, rmax}, {declared, declared}, kBlack, 1.0, true);
      legend.push_back({"declared #ga#dss#u", kBlack, LegendEntry::kDashed});
    }
    f.line({blo, blo}, {-0.25 * amax, 1.9 * amax}, plot::kGrey, 1.0, true);
    f.line({bhi, bhi}, {-0.25 * amax, 1.9 * amax}, plot::kGrey, 1.0, true);
    f.legend(legend, "tr");
    f.axes("r#dxy#u (d#d12#u)", "#ga#dss#u", m->heading() + ", bins of 30+", true);
    const auto a2 = column(t, "fourier_a2"), a1 = column(t, "fourier_a1");
    const auto a2s = column(t, "fourier_a2_supersonic"), count_s = column(t, "count_supersonic");
    std::vector<double> u, v1, v2, noise, us, v2s;
    for (std::size_t i = 0; i < rc.size(); ++i) {
      if (count[i] >= 30) {
        u.push_back(rc[i]);
        v1.push_back(a1[i]);
        v2.push_back(a2[i]);
        noise.push_back(4 / std::sqrt(count[i]));
      }
      if (count_s[i] >= 30) {
        us.push_back(rc[i]);
        v2s.push_back(std::min(a2s[i], 1.5));
      }
    }
    f.panel(Box{x0, x0 + 0.36, 0.14, 0.43}, 0, rmax, 0, 1.8);
    f.line(u, v2, plot::series_colour(0), 2.0);
    f.line(u, v1, plot::series_colour(1), 1.5);
    f.line(us, v2s, plot::series_colour(2), 1.5, true);
    f.line(u, noise, plot::kGrey, 1.0, true);
    char pt[96];
    if (std::isfinite(m->value("pitch_angle_deg")))
      std::snprintf(pt, sizeof pt, "m = 2 (pitch %.0f#(2218) from %.0f bins)", m->value("pitch_angle_deg"),
                    m->value("pitch_bins"));
    else
      std::snprintf(pt, sizeof pt, "m = 2 (no pitch: < 3 bins)");
    char pts[96];
    if (std::isfinite(m->value("pitch_angle_supersonic_deg")))
      std::snprintf(pts, sizeof pts, "m = 2, |M#dr#u| > 1 (pitch %.0f#(2218) from %.0f bins)",
                    m->value("pitch_angle_supersonic_deg"), m->value("pitch_bins_supersonic"));
    else
      std::snprintf(pts, sizeof pts, "m = 2, |M#dr#u| > 1");
    f.legend({LegendEntry(pt, plot::series_colour(0)), LegendEntry("m = 1", plot::series_colour(1)),
              LegendEntry(pts, plot::series_colour(2), LegendEntry::kDashed),
              LegendEntry("4 / sqrt(N)", plot::kGrey, LegendEntry::kDashed)},
             "tr");
    f.axes("r#dxy#u (d#d12#u)", "Fourier amplitude #gd#gS / #gS", "", true);
    ++k;
  }
  f.save();
}

}  // namespace

std::vector<std::string> write_paper_figures(const std::string& out_dir, const std::string& inviscid_dir,
                                             const std::string& viscous_dir) {
  const Model a = load(inviscid_dir, "inviscid"), b = load(viscous_dir, "viscous");
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir)) throw IoError(out_dir + ": output directory cannot be created");
  std::vector<std::string> files;
  auto file = [&](const char* name) {
    files.push_back((fs::path(out_dir) / name).string());
    return files.back();
  };
  particles_figure(file("fig1_particles.png"), a, b, false);
  particles_figure(file("fig2_supersonic.png"), a, b, true);
  const double R = xy_window(a, b);
  mach_bands_figure(file("fig3_mach_bands_inviscid.png"), a, R);
  mach_bands_figure(file("fig3_mach_bands_viscous.png"), b, R);
  rxy_z_figure(file("fig4_rxy_z.png"), a, b);
  j_t_figure(file("fig5_j_t.png"), a, b);
  accretion_figure(file("fig6_accretion.png"), a, b);
  line_figure(file("fig7_line.png"), a, b);
  tomogram_figure(file("fig8_tomograms.png"), a, b);
  shells_figure(file("fig9_mach_t_shells.png"), a, b);
  transport_figure(file("transport.png"), a, b);
  return files;
}

}  // namespace sphdisc::observe
