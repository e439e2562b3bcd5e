#pragma once
// A PNG as 8-bit RGB pixels, for the tests that look at the apps' figures.
// libpng's simplified API checks the signature and the CRCs of the image
// chunks and undoes the filters; a file it cannot decode gives an error.
#include <png.h>

#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace test {

struct Png {
  std::string error;  // empty when the file decoded
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;  // row-major, 3 bytes a pixel, alpha composed over white

  // Distinct colours, and those that are not grey (r, g, b not all equal):
  // axes, labels and an empty frame are grey, a rendered map adds colours.
  std::set<std::uint32_t> colours(bool coloured_only = false) const {
    std::set<std::uint32_t> s;
    for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) {
      if (coloured_only && rgb[i] == rgb[i + 1] && rgb[i + 1] == rgb[i + 2]) continue;
      s.insert((std::uint32_t(rgb[i]) << 16) | (std::uint32_t(rgb[i + 1]) << 8) | rgb[i + 2]);
    }
    return s;
  }
  // The fraction of pixels that are not the white background.
  double non_white() const {
    if (rgb.empty()) return 0;
    std::size_t white = 0;
    for (std::size_t i = 0; i + 2 < rgb.size(); i += 3)
      white += rgb[i] == 255 && rgb[i + 1] == 255 && rgb[i + 2] == 255;
    return 1.0 - static_cast<double>(white) / (rgb.size() / 3);
  }
};

inline Png read_png(const std::filesystem::path& p) {
  Png r;
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&img, p.c_str())) {
    r.error = img.message;
    return r;
  }
  img.format = PNG_FORMAT_RGB;
  r.rgb.resize(PNG_IMAGE_SIZE(img));
  const png_color white{255, 255, 255};
  if (!png_image_finish_read(&img, &white, r.rgb.data(), 0, nullptr)) {
    r.error = img.message;
    r.rgb.clear();
    png_image_free(&img);
    return r;
  }
  r.width = static_cast<int>(img.width);
  r.height = static_cast<int>(img.height);
  return r;
}

}  // namespace test
