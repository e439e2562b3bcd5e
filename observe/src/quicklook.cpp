#include "sphdisc/observe/quicklook.hpp"

#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <string>

#include "sphdisc/error.hpp"
#include "sphdisc/observe/atomic_output.hpp"
#include "raster.hpp"

namespace sphdisc::observe {
namespace {

using raster::Canvas;
using raster::Rgb;


// A perceptual black-purple-orange-yellow ramp (control points sampled from
// the 'inferno' colour map), linearly interpolated.
Rgb colour(double t) {
  static const double cp[][3] = {{0, 0, 4},      {40, 11, 84},  {101, 21, 110}, {159, 42, 99},
                                 {212, 72, 66},  {245, 125, 21}, {250, 193, 39}, {252, 255, 164}};
  t = std::clamp(t, 0.0, 1.0) * 7.0;
  const int i = std::min(6, static_cast<int>(t));
  const double f = t - i;
  Rgb c;
  for (int k = 0; k < 3; ++k)
    c[k] = static_cast<std::uint8_t>(std::lround(cp[i][k] + f * (cp[i + 1][k] - cp[i][k])));
  return c;
}

double percentile_scale(const std::vector<double>& v) {
  std::vector<double> pos;
  for (double x : v)
    if (x > 0 && std::isfinite(x)) pos.push_back(x);
  if (pos.empty()) return 1.0;
  const std::size_t k = static_cast<std::size_t>(0.995 * (pos.size() - 1));
  std::nth_element(pos.begin(), pos.begin() + k, pos.end());
  return pos[k] > 0 ? pos[k] : 1.0;
}

void write_png(const std::string& path, const Canvas& c) { write_rgb_png(path, c.w, c.h, c.px); }

}  // namespace

void write_map_png(const std::string& path, const DopplerMap& map,
                   const std::vector<OverlayCurve>& overlays) {
  const int n = map.grid.n;
  const int s = std::max(1, (512 + n - 1) / n);  // integer zoom to >= 512 px
  Canvas c(n * s, n * s, {0, 0, 0});
  const double top = percentile_scale(map.image);
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      const Rgb col = colour(map.at(ix, iy) / top);
      for (int a = 0; a < s; ++a)
        for (int b = 0; b < s; ++b) c.set(ix * s + a, (n - 1 - iy) * s + b, col);
    }
  const double px = map.grid.pixel_kms(), vm = map.grid.v_max_kms;
  auto X = [&](double vx) { return (vx + vm) / px * s; };
  auto Y = [&](double vy) { return (vm - vy) / px * s; };
  for (const auto& o : overlays) {
    Rgb col{255, 255, 255};
    if (o.name == "stream_ballistic") col = {0, 255, 255};
    if (o.name == "stream_keplerian") col = {60, 255, 60};
    if (o.vx.size() == 1) {
      c.cross(X(o.vx[0]), Y(o.vy[0]), 6, o.name == "primary" ? Rgb{255, 80, 80} : Rgb{255, 255, 255});
      continue;
    }
    for (std::size_t i = 1; i < o.vx.size(); ++i)
      c.line(X(o.vx[i - 1]), Y(o.vy[i - 1]), X(o.vx[i]), Y(o.vy[i]), col, 2);
  }
  char label[64];
  std::snprintf(label, sizeof label, "Vx,Vy +-%.0f km/s", vm);
  c.text(6, 6, label, {255, 255, 255});
  write_png(path, c);
}

void write_trailed_png(const std::string& path, const TrailedSpectra& s) {
  const int nv = s.velocity.n, np = static_cast<int>(s.phases.size());
  const int sx = std::max(1, 512 / std::max(1, nv)), sy = std::max(1, 512 / std::max(1, np));
  Canvas c(nv * sx, np * sy, {0, 0, 0});
  const double top = percentile_scale(s.flux);
  for (int k = 0; k < np; ++k)
    for (int j = 0; j < nv; ++j) {
      const Rgb col = colour(s.at(k, j) / top);
      for (int a = 0; a < sx; ++a)
        for (int b = 0; b < sy; ++b) c.set(j * sx + a, (np - 1 - k) * sy + b, col);
    }
  write_png(path, c);
}

void write_profiles_png(const std::string& path, const TrailedSpectra& s) {
  const int W = 720, H = 440, m = 30;  // margin: room for the labels
  Canvas c(W, H, {255, 255, 255});
  const double v0 = s.velocity.lower_edge(0), v1 = s.velocity.lower_edge(s.velocity.n);
  auto X = [&](double v) { return m + (v - v0) / (v1 - v0) * (W - 2 * m); };
  auto Y = [&](double f) { return H - m - f * (H - 2 * m); };
  for (double v = std::ceil(v0 / 500) * 500; v <= v1; v += 500) {
    c.line(X(v), m, X(v), H - m, v == 0 ? Rgb{120, 120, 120} : Rgb{215, 215, 215}, 1);
    char t[32];
    std::snprintf(t, sizeof t, "%.0f", v);
    c.text(static_cast<int>(X(v)) - 4 * static_cast<int>(std::string(t).size()), H - m + 6, t,
           {0, 0, 0});
  }
  c.text(W - m - 32, H - 12, "km/s", {0, 0, 0});
  c.line(m, m, W - m, m, {0, 0, 0});
  c.line(m, H - m, W - m, H - m, {0, 0, 0});
  c.line(m, m, m, H - m, {0, 0, 0});
  c.line(W - m, m, W - m, H - m, {0, 0, 0});
  static const Rgb pal[] = {{0, 0, 0}, {214, 39, 40}, {31, 119, 180}, {44, 160, 44},
                            {148, 103, 189}, {255, 127, 14}};
  for (std::size_t k = 0; k < s.phases.size(); ++k) {
    double peak = 0;
    for (int j = 0; j < s.velocity.n; ++j) peak = std::max(peak, s.at(k, j));
    char t[32];
    std::snprintf(t, sizeof t, "phase %.3g", s.phases[k]);
    if (k < 12) c.text(m + 8, m + 8 + 14 * static_cast<int>(k), t, pal[k % 6]);
    if (!(peak > 0)) continue;
    for (int j = 1; j < s.velocity.n; ++j)
      c.line(X(s.velocity.centre(j - 1)), Y(s.at(k, j - 1) / peak), X(s.velocity.centre(j)),
             Y(s.at(k, j) / peak), pal[k % 6], 2);
  }
  write_png(path, c);
}

void write_rgb_png(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgb) {
  AtomicOutput out(path);
  FILE* fp = std::fopen(out.temp_path().c_str(), "wb");
  if (!fp) throw IoError(path + ": cannot be written");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(fp);
    throw IoError(path + ": cannot be written (libpng)");
  }
  png_init_io(png, fp);
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y)
    png_write_row(png, const_cast<png_bytep>(&rgb[static_cast<std::size_t>(y) * width * 3]));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(fp) != 0) throw IoError(path + ": cannot be written");
  out.commit();
}

}  // namespace sphdisc::observe
