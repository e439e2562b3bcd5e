#include "sphdisc/observe/plot.hpp"

#include <plplot/plstream.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "sphdisc/error.hpp"

namespace sphdisc::observe::plot {
namespace {

std::mutex& plplot_mutex() {
  static std::mutex m;
  return m;
}

bool has_pngcairo() {
  // plgDevs fills caller-owned arrays of *n entries (the last one NULL).
  const char* menu[256] = {};
  const char* names[256] = {};
  int n = 256;
  const char** mp = menu;
  const char** np = names;
  plgDevs(&mp, &np, &n);
  for (int i = 0; i < n; ++i)
    if (names[i] && std::strcmp(names[i], "pngcairo") == 0) return true;
  return false;
}

// Colour map control points: position 0..1, then r, g, b in 0..255.
struct ControlPoint {
  double t, r, g, b;
};
const std::vector<ControlPoint>& control_points(ColourMap m) {
  // 'inferno' (van der Walt & Smith, matplotlib) sampled at eight points.
  static const std::vector<ControlPoint> seq = {
      {0 / 7.0, 0, 0, 4},       {1 / 7.0, 40, 11, 84},   {2 / 7.0, 101, 21, 110},
      {3 / 7.0, 159, 42, 99},   {4 / 7.0, 212, 72, 66},  {5 / 7.0, 245, 125, 21},
      {6 / 7.0, 250, 193, 39},  {7 / 7.0, 252, 255, 164}};
  // ColorBrewer RdBu, five points, blue for negative.
  static const std::vector<ControlPoint> div = {{0.0, 33, 102, 172},   {0.25, 103, 169, 207},
                                                {0.5, 247, 247, 247},  {0.75, 239, 138, 98},
                                                {1.0, 178, 24, 43}};
  return m == ColourMap::kSequential ? seq : div;
}

// Glyphs a PLplot string draws: UTF-8 characters, less the escapes (#u, #d
// and ## take none, #g takes the Greek letter that follows).
std::size_t glyph_count(const std::string& s) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == '#' && i + 1 < s.size()) {
      const char e = s[i + 1];
      ++i;
      if (e == '#' || e == 'g') ++n;
      continue;
    }
    if ((c & 0xC0) != 0x80) ++n;  // not a UTF-8 continuation byte
  }
  return n;
}

// Width of a line of text in mm, at character height ht_mm. PLplot's public
// API cannot measure what the cairo driver draws; DejaVu Sans averages about
// 0.65 of the character height a glyph (digits 0.83): 0.75 errs on the wide side.
double text_width_mm(const std::string& s, double ht_mm) { return 0.75 * ht_mm * glyph_count(s); }

// Width, in character heights, of the widest tick label PLplot writes on a
// linear axis over [lo, hi]: its automatic tick spacing (pldtik: 1, 2 or 5 x
// 10^n, 4-10 intervals) and fixed-point precision (pldprec with 6 digits:
// enough decimals to resolve the spacing). A log axis writes 10 and a
// superscript exponent. Digits of DejaVu Sans are ~0.9 of the character
// height wide, '.' ~0.45, '-' ~0.7 (measured on the cairo PNGs, erring wide).
double tick_label_width(double lo, double hi, bool log_axis) {
  auto width = [](const char* t) {
    double w = 0;
    for (const char* c = t; *c; ++c) w += *c == '.' ? 0.45 : *c == '-' ? 0.7 : 0.9;
    return w;
  };
  const double span = std::abs(hi - lo);
  if (!(span > 0) || !std::isfinite(span)) return 0.0;
  if (log_axis) {
    char e[32];
    std::snprintf(e, sizeof e, "%d", static_cast<int>(std::floor(std::min(lo, hi))));
    const double w_lo = width(e);
    std::snprintf(e, sizeof e, "%d", static_cast<int>(std::ceil(std::max(lo, hi))));
    return width("10") + 0.75 * std::max(w_lo, width(e));
  }
  double t1 = std::log10(span);
  int np = static_cast<int>(std::floor(t1));
  t1 -= np;
  double step;
  if (t1 > 0.7781512503) step = 2;
  else if (t1 > 0.4771212549) step = 1;
  else if (t1 > 0.1760912591) step = 5, --np;
  else step = 2, --np;
  step *= std::pow(10.0, np);
  const int prec = std::max(-static_cast<int>(std::floor(std::log10(step))), 0);
  double widest = 0;
  const double a = std::min(lo, hi), b = std::max(lo, hi);
  for (double k = std::ceil(a / step - 1e-9); k * step <= b + 1e-9 * step; ++k) {
    char t[64];
    std::snprintf(t, sizeof t, "%.*f", prec, std::abs(k) < 0.5 ? 0.0 : k * step);
    widest = std::max(widest, width(t));
  }
  return widest;
}

// The y label clear of the widest tick label (written 0.8 character heights
// from the axis), with room for a subscript on the label's axis side.
double y_label_displacement(double y0, double y1, bool log_y) {
  return std::max(4.2, 0.8 + tick_label_width(y0, y1, log_y) + 0.7);
}

}  // namespace

double Figure::left_room(double y0, double y1, bool log_y) {
  PLFLT def, ht;
  pls_->gchr(def, ht);
  // The label's own line beyond its displacement: a character height and a
  // superscript above it (1.8 character heights).
  return (y_label_displacement(y0, y1, log_y) + 1.8) * ht / page_mm_.first;
}

Colour series_colour(std::size_t k) {
  static const Colour c[] = {{31, 119, 180}, {214, 39, 40},   {44, 160, 44},  {148, 103, 189},
                             {255, 127, 14}, {140, 86, 75},   {227, 119, 194}, {127, 127, 127},
                             {188, 189, 34}, {23, 190, 207}};
  return c[k % 10];
}

Figure::Figure(const std::string& path, int width, int height)
    : lock_(plplot_mutex()), out_(path) {
  if (!has_pngcairo())
    throw IoError(path + ": cannot be written: PLplot has no 'pngcairo' device "
                         "(Debian: install plplot-driver-cairo)");
  // PLplot ends the program when it cannot open its file: find out first.
  if (FILE* f = std::fopen(out_.temp_path().c_str(), "wb")) {
    std::fclose(f);
  } else {
    throw IoError(path + ": cannot be written");
  }
  pls_ = std::make_unique<plstream>();
  pls_->sdev("pngcairo");
  pls_->sfnam(out_.temp_path().c_str());
  pls_->spage(0, 0, width, height, 0, 0);
  pls_->scolbg(255, 255, 255);
  pls_->scmap0n(64);
  pls_->init();
  palette_ = {kWhite};  // index 0 is the background
  pls_->adv(0);
  {
    PLFLT x0, x1, y0, y1;
    pls_->gspa(x0, x1, y0, y1);  // known once the page is begun
    page_mm_ = {x1 - x0, y1 - y0};
  }
  pls_->schr(0, 1.0);
  // Plain tick labels up to six digits (no "(x10^3)" beside the axis).
  pls_->sxax(6, 0);
  pls_->syax(6, 0);
  pls_->col0(colour_index(kBlack));
}

Figure::~Figure() {
  // Unsaved (an exception on the way): end the stream; AtomicFile removes the file.
  pls_.reset();
}

int Figure::colour_index(Colour c) {
  for (std::size_t i = 0; i < palette_.size(); ++i)
    if (palette_[i].r == c.r && palette_[i].g == c.g && palette_[i].b == c.b) return static_cast<int>(i);
  if (palette_.size() >= 64) return 1;
  palette_.push_back(c);
  const int i = static_cast<int>(palette_.size() - 1);
  pls_->scol0(i, c.r, c.g, c.b);
  return i;
}

void Figure::panel(Box a, double x0, double x1, double y0, double y1, bool equal_scale, bool log_x,
                   bool log_y) {
  log_x_ = log_x;
  log_y_ = log_y;
  x0_ = x0;
  x1_ = x1;
  y0_ = y0;
  y1_ = y1;
  if (equal_scale)
    pls_->vpas(a.x0, a.x1, a.y0, a.y1, (y1 - y0) / (x1 - x0));
  else
    pls_->vpor(a.x0, a.x1, a.y0, a.y1);
  pls_->wind(x0, x1, y0, y1);
}

void Figure::axes(const std::string& x_label, const std::string& y_label, const std::string& title,
                  bool grid) {
  pls_->col0(colour_index(kBlack));
  pls_->width(1.0);
  pls_->lsty(1);
  std::string xo = "bcnst", yo = "bcnstv";
  if (log_x_) xo += "l";
  if (log_y_) yo += "l";
  if (grid) {
    pls_->col0(colour_index({220, 220, 220}));
    pls_->box(log_x_ ? "gl" : "g", 0, 0, log_y_ ? "gl" : "g", 0, 0);
    pls_->col0(colour_index(kBlack));
  }
  pls_->box(xo.c_str(), 0, 0, yo.c_str(), 0, 0);
  // Labels along the panel, in smaller type where they would be longer than
  // it; the x label clear of the superscripts in the tick labels' line.
  PLFLT vx0, vx1, vy0, vy1, def, ht;
  pls_->gvpd(vx0, vx1, vy0, vy1);
  pls_->gchr(def, ht);
  auto along = [&](const char* side, double disp, double length_mm, const std::string& s) {
    if (s.empty()) return;
    const double k = std::min(1.0, 0.98 * length_mm / text_width_mm(s, def));
    pls_->schr(0, k);
    pls_->mtex(side, disp / k, 0.5, 0.5, s.c_str());  // displacement in the smaller type's heights
    pls_->schr(0, 1.0);
  };
  const double page_w = page_mm_.first, page_h = page_mm_.second;
  along("b", 3.3, (vx1 - vx0) * page_w, x_label);
  along("l", y_label_displacement(y0_, y1_, log_y_), (vy1 - vy0) * page_h, y_label);
  along("t", 1.2, (vx1 - vx0) * page_w, title);
}

void Figure::image(const std::vector<double>& z, int nx, int ny, double lo, double hi, ColourMap map) {
  const auto& cp = control_points(map);
  std::vector<PLFLT> t, r, g, b;
  for (const auto& p : cp) {
    t.push_back(p.t);
    r.push_back(p.r / 255.0);
    g.push_back(p.g / 255.0);
    b.push_back(p.b / 255.0);
  }
  pls_->scmap1n(256);
  pls_->scmap1l(true, static_cast<PLINT>(t.size()), t.data(), r.data(), g.data(), b.data(), nullptr);
  if (!(hi > lo)) hi = lo + 1;
  // PLplot wants data[ix][iy]; values outside [zmin, zmax] are not drawn, so
  // clamp real values into the range and push NaN below it (left blank).
  const double blank = lo - (hi - lo);
  std::vector<PLFLT> buf(static_cast<std::size_t>(nx) * ny);
  std::vector<const PLFLT*> cols(nx);
  for (int ix = 0; ix < nx; ++ix) {
    cols[ix] = &buf[static_cast<std::size_t>(ix) * ny];
    for (int iy = 0; iy < ny; ++iy) {
      const double v = z[static_cast<std::size_t>(iy) * nx + ix];
      buf[static_cast<std::size_t>(ix) * ny + iy] = std::isnan(v) ? blank : std::clamp(v, lo, hi);
    }
  }
  // plimagefr, not plimage: plimage scales the colours to the data's own
  // extremes, this one to [lo, hi] as the colour bar says.
  pls_->imagefr(cols.data(), nx, ny, x0_, x1_, y0_, y1_, lo, hi, lo, hi, nullptr, nullptr);
}

void Figure::colour_bar(const std::string& label, double lo, double hi, ColourMap, bool clipped_low,
                        bool clipped_high) {
  PLINT opt = PL_COLORBAR_IMAGE;
  if (clipped_low) opt |= PL_COLORBAR_CAP_LOW;
  if (clipped_high) opt |= PL_COLORBAR_CAP_HIGH;
  PLINT label_opts[] = {PL_COLORBAR_LABEL_RIGHT};
  const char* labels[] = {""};
  const char* axis_opts[] = {"bcvtm"};
  PLFLT ticks[] = {0.0};
  PLINT sub_ticks[] = {0};
  PLINT n_values[] = {2};
  const PLFLT values[] = {lo, hi};
  const PLFLT* vals[] = {values};
  PLFLT w = 0, h = 0;
  pls_->col0(colour_index(kBlack));
  pls_->width(1.0);
  pls_->colorbar(&w, &h, opt, PL_POSITION_RIGHT | PL_POSITION_OUTSIDE | PL_POSITION_VIEWPORT, 0.03,
                 0.0, 0.035, clipped_low || clipped_high ? 0.92 : 1.0, 0, colour_index(kBlack), 1,
                 0.0, 1.0, 0, 0, 1, label_opts, labels, 1, axis_opts, ticks, sub_ticks, n_values,
                 vals);
  // The label, clear of the tick labels: PLplot's own colour-bar label sits
  // too close to them for the superscripts of units. Displacement in
  // character heights from the panel's right edge: the bar's offset and width
  // (0.065 of the panel width), then the widest tick label, estimated from
  // the range (integer digits, a sign, and the decimals of PLplot's step).
  PLFLT vx0, vx1, vy0, vy1, def, ht;
  pls_->gvpd(vx0, vx1, vy0, vy1);
  pls_->gchr(def, ht);
  const double bar_mm = 0.065 * (vx1 - vx0) * page_mm_.first;
  const double top = std::max(std::abs(lo), std::abs(hi));
  const int digits = top >= 1 ? static_cast<int>(std::floor(std::log10(top))) + 1 : 1;
  int decimals = 0;
  if (hi > lo) {
    // PLplot's own choice of step (pldtik): 2, 1, 0.5 or 0.2 times the
    // range's decade for a mantissa above 6, 3, 1.5 or below.
    const double t = std::log10(hi - lo);
    int np = static_cast<int>(std::floor(t));
    if (t - np <= std::log10(3.0)) --np;
    decimals = std::max(0, -np);
  }
  const int chars = digits + (decimals ? decimals + 1 : 0) + (lo < 0 ? 1 : 0);
  const double disp = bar_mm / ht + 1.4 + 0.8 * chars + 1.0;
  const double k = std::min(1.0, 0.98 * (vy1 - vy0) * page_mm_.second / text_width_mm(label, def));
  pls_->schr(0, k);
  pls_->mtex("r", disp / k, 0.5, 0.5, label.c_str());
  pls_->schr(0, 1.0);
}

void Figure::line(const std::vector<double>& x, const std::vector<double>& y, Colour c, double width,
                  bool dashed) {
  if (x.size() < 2) return;
  pls_->col0(colour_index(c));
  pls_->width(width);
  pls_->lsty(dashed ? 2 : 1);
  pls_->line(static_cast<PLINT>(x.size()), x.data(), y.data());
  pls_->lsty(1);
  pls_->width(1.0);
}

void Figure::symbols(const std::vector<double>& x, const std::vector<double>& y, Colour c,
                     const std::string& glyph, double scale) {
  if (x.empty()) return;
  pls_->col0(colour_index(c));
  pls_->schr(0, scale);
  pls_->string(static_cast<PLINT>(x.size()), x.data(), y.data(), glyph.c_str());
  pls_->schr(0, 1.0);
}

void Figure::dots(const std::vector<double>& x, const std::vector<double>& y, Colour c) {
  if (x.empty()) return;
  pls_->col0(colour_index(c));
  pls_->poin(static_cast<PLINT>(x.size()), x.data(), y.data(), 1);
}

void Figure::text(double x, double y, const std::string& s, Colour c, double scale) {
  pls_->col0(colour_index(c));
  pls_->schr(0, scale);
  pls_->ptex(x, y, 1, 0, 0, s.c_str());
  pls_->schr(0, 1.0);
  pls_->col0(colour_index(kBlack));
}

void Figure::side_text(const char* side, double displacement, double position, double justification,
                       const std::string& s, double scale) {
  pls_->col0(colour_index(kBlack));
  pls_->schr(0, scale);
  pls_->mtex(side, displacement, position, justification, s.c_str());
  pls_->schr(0, 1.0);
}

void Figure::legend(const std::vector<LegendEntry>& e, const std::string& where, bool dark) {
  if (e.empty()) return;
  const PLINT n = static_cast<PLINT>(e.size());
  std::vector<PLINT> opt(n), text_col(n), line_col(n), line_style(n), sym_col(n), sym_num(n, 1);
  std::vector<PLFLT> line_w(n, 2.0), sym_scale(n, 1.0);
  std::vector<const char*> text(n), sym(n);
  const int fg = colour_index(dark ? kWhite : kBlack);
  for (PLINT i = 0; i < n; ++i) {
    opt[i] = e[i].kind == LegendEntry::kSymbol ? PL_LEGEND_SYMBOL : PL_LEGEND_LINE;
    text_col[i] = fg;
    line_col[i] = sym_col[i] = colour_index(e[i].colour);
    line_style[i] = e[i].kind == LegendEntry::kDashed ? 2 : 1;
    text[i] = e[i].text.c_str();
    sym[i] = e[i].symbol.empty() ? "●" : e[i].symbol.c_str();
  }
  // Inside the panel, one entry a row: a row of entries above the panel
  // outgrows the page with labels such as "Keplerian disc along the stream".
  PLINT position = PL_POSITION_VIEWPORT | PL_POSITION_INSIDE;
  position |= where[0] == 't' ? PL_POSITION_TOP : PL_POSITION_BOTTOM;
  position |= where[1] == 'l' ? PL_POSITION_LEFT : PL_POSITION_RIGHT;
  const int bg = colour_index(dark ? Colour{40, 40, 40} : kWhite);
  PLFLT w = 0, h = 0;
  pls_->legend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, position, 0.02,
               0.02, 0.06, bg, colour_index(kGrey), 1, 0, 0, n, opt.data(), 0.8,
               0.8, 1.6, 0.0, text_col.data(), text.data(), nullptr, nullptr, nullptr, nullptr,
               line_col.data(), line_style.data(), line_w.data(), sym_col.data(), sym_scale.data(),
               sym_num.data(), sym.data());
  pls_->col0(colour_index(kBlack));
}

void Figure::page_title(const std::string& s, double scale) {
  pls_->vpor(0, 1, 0, 1);
  pls_->wind(0, 1, 0, 1);
  pls_->col0(colour_index(kBlack));
  // Smaller type for a title that would not fit in 94% of the page's width.
  PLFLT def, ht, px0, px1, py0, py1;
  pls_->gchr(def, ht);
  pls_->gspa(px0, px1, py0, py1);
  const double w = text_width_mm(s, def);
  if (w > 0) scale = std::min(scale, 0.94 * (px1 - px0) / w);
  pls_->schr(0, scale);
  pls_->mtex("t", -1.8, 0.5, 0.5, s.c_str());
  pls_->schr(0, 1.0);
}

void Figure::save() {
  pls_.reset();  // plend1 for this stream: writes the PNG
  out_.commit();
}

double decade_scale(double magnitude) {
  if (!(magnitude > 0) || !std::isfinite(magnitude)) return 1.0;
  const int e = static_cast<int>(std::floor(std::log10(magnitude)));
  const int k = e >= -2 && e < 3 ? 0 : 3 * static_cast<int>(std::floor(e / 3.0));
  return std::pow(10.0, k);
}

std::string decade_label(double scale) {
  if (scale == 1.0) return "";
  char b[32];
  std::snprintf(b, sizeof b, "10#u%d#d ", static_cast<int>(std::lround(std::log10(scale))));
  return b;
}

double quantile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return 0;
  const std::size_t k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

void doppler_overlays(Figure& f, const std::vector<OverlayCurve>& overlays) {
  if (overlays.empty()) return;
  const Colour lobe{255, 255, 255}, ballistic{0, 230, 255}, kepler{90, 255, 90}, primary{255, 70, 70};
  std::vector<LegendEntry> legend;
  for (const auto& o : overlays) {
    if (o.name == "roche_lobe_secondary") {
      f.line(o.vx, o.vy, lobe, 2.0);
      legend.push_back({"Roche lobe", lobe});
    } else if (o.name == "stream_ballistic") {
      f.line(o.vx, o.vy, ballistic, 2.0);
      legend.push_back({"ballistic stream", ballistic});
    } else if (o.name == "stream_keplerian") {
      f.line(o.vx, o.vy, kepler, 2.0, true);
      legend.push_back({"Kepler along stream", kepler, LegendEntry::kDashed});
    } else if (o.name == "primary" || o.name == "secondary") {
      const Colour c = o.name == "primary" ? primary : lobe;
      f.symbols(o.vx, o.vy, c, "+", 2.0);
      legend.push_back({o.name == "primary" ? "primary" : "secondary", c, LegendEntry::kSymbol, "+"});
    }
  }
  f.legend(legend, "tl", true);
}

}  // namespace sphdisc::observe::plot
