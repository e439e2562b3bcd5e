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

namespace sphdisc::observe {
namespace {

using Rgb = std::array<std::uint8_t, 3>;

// 3x5 glyphs, five rows of three bits, top row first. Letters are small caps.
std::uint16_t glyph(char ch) {
  auto gl = [](int a, int b, int c, int d, int e) {
    return static_cast<std::uint16_t>((a << 12) | (b << 9) | (c << 6) | (d << 3) | e);
  };
  if (ch >= 'A' && ch <= 'Z') ch = static_cast<char>(ch - 'A' + 'a');
  switch (ch) {
    case '0': return gl(7, 5, 5, 5, 7);
    case '1': return gl(2, 6, 2, 2, 7);
    case '2': return gl(7, 1, 7, 4, 7);
    case '3': return gl(7, 1, 7, 1, 7);
    case '4': return gl(5, 5, 7, 1, 1);
    case '5': return gl(7, 4, 7, 1, 7);
    case '6': return gl(7, 4, 7, 5, 7);
    case '7': return gl(7, 1, 1, 1, 1);
    case '8': return gl(7, 5, 7, 5, 7);
    case '9': return gl(7, 5, 7, 1, 7);
    case '-': return gl(0, 0, 7, 0, 0);
    case '+': return gl(0, 2, 7, 2, 0);
    case '.': return gl(0, 0, 0, 0, 2);
    case '=': return gl(0, 7, 0, 7, 0);
    case '(': return gl(1, 2, 2, 2, 1);
    case ')': return gl(4, 2, 2, 2, 4);
    case '_': return gl(0, 0, 0, 0, 7);
    case '/': return gl(1, 1, 2, 4, 4);
    case ',': return gl(0, 0, 0, 2, 4);
    case 'a': return gl(2, 5, 7, 5, 5);
    case 'b': return gl(6, 5, 6, 5, 6);
    case 'c': return gl(7, 4, 4, 4, 7);
    case 'd': return gl(6, 5, 5, 5, 6);
    case 'e': return gl(7, 4, 6, 4, 7);
    case 'f': return gl(7, 4, 6, 4, 4);
    case 'g': return gl(7, 4, 5, 5, 7);
    case 'h': return gl(5, 5, 7, 5, 5);
    case 'i': return gl(7, 2, 2, 2, 7);
    case 'k': return gl(5, 5, 6, 5, 5);
    case 'l': return gl(4, 4, 4, 4, 7);
    case 'm': return gl(5, 7, 7, 5, 5);
    case 'n': return gl(6, 5, 5, 5, 5);
    case 'o': return gl(7, 5, 5, 5, 7);
    case 'p': return gl(7, 5, 7, 4, 4);
    case 'q': return gl(7, 5, 5, 7, 1);
    case 'r': return gl(6, 5, 6, 5, 5);
    case 's': return gl(7, 4, 7, 1, 7);
    case 't': return gl(7, 2, 2, 2, 2);
    case 'u': return gl(5, 5, 5, 5, 7);
    case 'v': return gl(5, 5, 5, 5, 2);
    case 'w': return gl(5, 5, 7, 7, 5);
    case 'x': return gl(5, 5, 2, 5, 5);
    case 'y': return gl(5, 5, 2, 2, 2);
    case 'z': return gl(7, 1, 2, 4, 7);
    default: return 0;
  }
}

struct Canvas {
  int w, h;
  std::vector<std::uint8_t> px;
  Canvas(int w_, int h_) : w(w_), h(h_), px(static_cast<std::size_t>(w_) * h_ * 3, 255) {}
  void set(int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    std::copy(c.begin(), c.end(), &px[(static_cast<std::size_t>(y) * w + x) * 3]);
  }
  void line(double x0d, double y0d, double x1d, double y1d, Rgb c, int thick = 1) {
    int x0 = static_cast<int>(std::lround(x0d)), y0 = static_cast<int>(std::lround(y0d));
    const int x1 = static_cast<int>(std::lround(x1d)), y1 = static_cast<int>(std::lround(y1d));
    const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
    const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    int err = dx + dy;
    for (;;) {
      for (int a = 0; a < thick; ++a)
        for (int b = 0; b < thick; ++b) set(x0 + a - thick / 2, y0 + b - thick / 2, c);
      if (x0 == x1 && y0 == y1) break;
      const int e2 = 2 * err;
      if (e2 >= dy) { err += dy; x0 += sx; }
      if (e2 <= dx) { err += dx; y0 += sy; }
    }
  }
  void disc(double xc, double yc, int r, Rgb c) {
    for (int a = -r; a <= r; ++a)
      for (int b = -r; b <= r; ++b)
        if (a * a + b * b <= r * r) set(static_cast<int>(std::lround(xc)) + a, static_cast<int>(std::lround(yc)) + b, c);
  }
  void text(int x, int y, const std::string& t, Rgb c, int scale = 2) {
    for (char ch : t) {
      const std::uint16_t gph = glyph(ch);
      for (int row = 0; row < 5; ++row)
        for (int col = 0; col < 3; ++col)
          if (gph & (1u << (14 - (row * 3 + col))))
            for (int a = 0; a < scale; ++a)
              for (int b = 0; b < scale; ++b) set(x + col * scale + a, y + row * scale + b, c);
      x += 4 * scale;
    }
  }
};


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
  const Rgb black{0, 0, 0}, grey{200, 200, 200}, blue{31, 119, 180}, orange{255, 127, 14},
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
    const Rgb col = i == 0 ? black : w.entry.kernel == KernelKind::kWendlandC2 ? orange : blue;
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
  write_rgb_png(path, c.w, c.h, c.px);
}

}  // namespace sphdisc::observe
