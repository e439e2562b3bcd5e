#pragma once
// The one plotting module behind every PNG the apps write: a thin wrapper over
// PLplot's C++ API (plstream) on the cairo PNG device. A Figure is a page of
// fixed pixel size with panels; each panel has world coordinates, labelled
// axes, images with a colour bar, curves, points and a legend. The file is
// written atomically on save(). Public so that the studies above observe
// (apps/studies) draw with the same module; PLplot itself stays private.
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "sphdisc/files.hpp"
#include "sphdisc/observe/overlays.hpp"

class plstream;

namespace sphdisc::observe::plot {

struct Colour {
  int r = 0, g = 0, b = 0;
};
inline constexpr Colour kBlack{0, 0, 0}, kWhite{255, 255, 255}, kGrey{150, 150, 150};
// Categorical colours for curves and point sets (the Tableau 10 set).
Colour series_colour(std::size_t k);

enum class ColourMap {
  kSequential,  // black-purple-orange-yellow ('inferno' control points): intensities
  kDiverging,   // blue-white-red: signed quantities, white at 0
};

// A rectangle in normalised page coordinates (0..1, origin bottom left).
struct Box {
  double x0, x1, y0, y1;
};

struct LegendEntry {
  enum Kind { kLine, kDashed, kSymbol };
  std::string text;
  Colour colour;
  Kind kind = kLine;
  std::string symbol;  // for kSymbol: a UTF-8 glyph, e.g. "●", "○", "+"
  LegendEntry(std::string t, Colour c, Kind k = kLine, std::string glyph = "")
      : text(std::move(t)), colour(c), kind(k), symbol(std::move(glyph)) {}
};

class Figure {
 public:
  // A page of width x height pixels on a white background. Throws IoError when
  // `path` cannot be written, or when PLplot's cairo driver is missing.
  Figure(const std::string& path, int width, int height);
  ~Figure();
  Figure(const Figure&) = delete;
  Figure& operator=(const Figure&) = delete;

  // The next panel: `area` on the page, world box [x0, x1] x [y0, y1].
  // equal_scale: the viewport is shrunk (centred in `area`) so that one unit is
  // as long on both axes (Doppler maps are square in velocity). log_x / log_y:
  // the limits are log10 of the data range and the axes are logarithmic.
  void panel(Box area, double x0, double x1, double y0, double y1, bool equal_scale = false,
             bool log_x = false, bool log_y = false);
  // Frame, ticks, tick labels and axis labels of the current panel (PLplot
  // escapes: #u superscript, #d subscript). Empty labels are left out; a
  // label longer than its side is drawn in smaller type.
  void axes(const std::string& x_label, const std::string& y_label, const std::string& title = "",
            bool grid = false);
  // The page width (a fraction) that axes() needs left of a panel with world
  // y range [y0, y1] for its tick labels and y label: panels placed at
  // least this far from the page's left edge are not clipped.
  double left_room(double y0, double y1, bool log_y = false);
  // Values z[iy * nx + ix] on a uniform nx x ny grid covering the panel's world
  // box, coloured over [lo, hi] (values outside are drawn at the end colours;
  // NaN is left blank).
  void image(const std::vector<double>& z, int nx, int ny, double lo, double hi, ColourMap map);
  // A colour bar right of the current panel for the last image: its quantity
  // and unit as `label`; arrows at the ends that were clipped.
  void colour_bar(const std::string& label, double lo, double hi, ColourMap map, bool clipped_low,
                  bool clipped_high);
  void line(const std::vector<double>& x, const std::vector<double>& y, Colour c, double width = 2.0,
            bool dashed = false);
  // One glyph per point (UTF-8, e.g. "●", "○", "×"), `scale` times the text height.
  void symbols(const std::vector<double>& x, const std::vector<double>& y, Colour c,
               const std::string& glyph, double scale = 1.0);
  // Single-pixel dots, for many particles.
  void dots(const std::vector<double>& x, const std::vector<double>& y, Colour c);
  // Text in world coordinates, left-justified at (x, y).
  void text(double x, double y, const std::string& s, Colour c = kBlack, double scale = 1.0);
  // Text outside the panel: side "t", "b", "l", "r"; displacement in
  // character heights; position 0..1 along the side; justification 0..1.
  void side_text(const char* side, double displacement, double position, double justification,
                 const std::string& s, double scale = 1.0);
  // A legend in a box in the panel's corner ("tl", "tr", "bl", "br"). dark:
  // a dark box with white text, for legends over images.
  void legend(const std::vector<LegendEntry>& entries, const std::string& where, bool dark = false);

  // A line of text centred at the top of the page, in smaller type when it
  // would be wider than 94% of the page.
  void page_title(const std::string& s, double scale = 1.1);

  // Renders and renames the file onto its final name.
  void save();

 private:
  int colour_index(Colour c);
  std::unique_lock<std::mutex> lock_;  // PLplot keeps global state: one figure at a time
  AtomicFile out_;
  std::unique_ptr<plstream> pls_;
  std::vector<Colour> palette_;
  std::pair<double, double> page_mm_{1, 1};  // the page's width and height in mm
  double x0_ = 0, x1_ = 1, y0_ = 0, y1_ = 1;
  bool log_x_ = false, log_y_ = false, ended_ = false;
};

// 1 for magnitudes in [0.01, 1000), else 10^k (k a multiple of 3) with the
// data's magnitude divided by it in [1, 1000): plotted values are divided by
// it and the axis label says "10^k" (no tick labels like 0.000012).
double decade_scale(double magnitude);
// "10#u-3#d " for 1e-3, "" for 1: the factor to put in a label.
std::string decade_label(double scale);
// The q-quantile of the finite values (0 if none).
double quantile(std::vector<double> v, double q);

// The Roche lobe, stream and stars over a Doppler map (velocities, km/s) with
// their legend in the top-left corner (where Doppler maps are dark).
void doppler_overlays(Figure& f, const std::vector<OverlayCurve>& overlays);

}  // namespace sphdisc::observe::plot
