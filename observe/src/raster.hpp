#pragma once
// The small raster the quick-look and trade-off PNGs are drawn on: an RGB
// canvas with clipped lines, discs, crosses and a 3x5 pixel font. Internal to
// the observe library (written out by write_rgb_png, quicklook.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace sphdisc::observe::raster {

using Rgb = std::array<std::uint8_t, 3>;

// 3x5 glyphs, five rows of three bits, top row first. Letters are small caps.
inline std::uint16_t glyph(char ch) {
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
  Canvas(int w_, int h_, Rgb bg = {255, 255, 255}) : w(w_), h(h_), px(static_cast<std::size_t>(w_) * h_ * 3) {
    for (std::size_t i = 0; i < px.size(); i += 3) std::copy(bg.begin(), bg.end(), &px[i]);
  }
  void set(int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    std::copy(c.begin(), c.end(), &px[(static_cast<std::size_t>(y) * w + x) * 3]);
  }
  // Bresenham line, `thick` pixels wide (a square brush).
  void line(double x0d, double y0d, double x1d, double y1d, Rgb c, int thick = 1) {
    if (!std::isfinite(x0d + y0d + x1d + y1d)) return;
    // Clip crudely: skip segments far outside (avoid giant loops).
    const double lim = 4.0 * std::max(w, h);
    if (std::abs(x0d) > lim || std::abs(x1d) > lim || std::abs(y0d) > lim || std::abs(y1d) > lim) return;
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
  // Text in a 3x5 pixel font scaled by `scale` (digits, '-', '.', '/', '+',
  // space and the few letters the labels need); (x, y) is the top-left corner.
  void text(int x, int y, const std::string& t, Rgb c, int scale = 2) {
    for (char ch : t) {
      const std::uint16_t g = glyph(ch);
      for (int row = 0; row < 5; ++row)
        for (int col = 0; col < 3; ++col)
          if (g & (1u << (14 - (row * 3 + col))))
            for (int a = 0; a < scale; ++a)
              for (int b = 0; b < scale; ++b) set(x + col * scale + a, y + row * scale + b, c);
      x += 4 * scale;
    }
  }
  void disc(double xc, double yc, int r, Rgb c) {
    for (int a = -r; a <= r; ++a)
      for (int b = -r; b <= r; ++b)
        if (a * a + b * b <= r * r) set(static_cast<int>(std::lround(xc)) + a, static_cast<int>(std::lround(yc)) + b, c);
  }
  void cross(double x, double y, int r, Rgb c) {
    line(x - r, y, x + r, y, c, 2);
    line(x, y - r, x, y + r, c, 2);
  }
};

}  // namespace sphdisc::observe::raster
