// Observed spectra from an ASCII list: one spectrum file per line with its
// phase (and optional phase width), each file two columns, wavelength and flux.
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "observed_raw.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/observed.hpp"

namespace sphdisc::observe {
namespace fs = std::filesystem;
using detail::RawSpectrum;

namespace {

// Splits a line into whitespace-separated fields, dropping a '#' comment.
std::vector<std::string> fields(const std::string& line) {
  std::string l = line.substr(0, line.find('#'));
  std::istringstream is(l);
  std::vector<std::string> out;
  for (std::string w; is >> w;) out.push_back(w);
  return out;
}

bool parse_double(const std::string& s, double& v) {
  errno = 0;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && errno != ERANGE;
}

RawSpectrum read_ascii_spectrum(const fs::path& file, const std::string& name,
                                const std::string& listed_at) {
  std::ifstream in(file);
  if (!in)
    throw InputError(listed_at + ": spectrum file '" + name + "' not found (looked for " +
                     file.string() + ")");
  RawSpectrum s;
  s.name = name;
  s.where = file.string();
  std::string line;
  for (std::size_t ln = 1; std::getline(in, line); ++ln) {
    const auto w = fields(line);
    if (w.empty()) continue;
    double x, f;
    const std::string at = file.string() + ":" + std::to_string(ln);
    if (w.size() < 2 || !parse_double(w[0], x) || !parse_double(w[1], f))
      throw InputError(at + ": expected two numbers (wavelength in Angstrom, flux), got '" +
                       line + "'");
    if (!std::isfinite(x)) throw InputError(at + ": wavelength is not finite");
    if (!std::isfinite(f))
      throw InputError(at + ": flux is " + w[1] +
                       "; NaN or infinite fluxes are not accepted (remove or interpolate the "
                       "bad pixels)");
    s.x.push_back(x);
    s.f.push_back(f);
  }
  if (s.x.size() < 2) throw InputError(file.string() + ": fewer than 2 data lines");
  return s;
}

}  // namespace

ObservedSpectra read_observed_ascii(const std::string& list_path, const ObservedOptions& o) {
  std::ifstream in(list_path);
  if (!in) throw InputError(list_path + ": list file not found or unreadable");
  if (!(o.rest_wavelength_A > 0))
    throw InputError(list_path + ": no rest wavelength (an ASCII set carries none; give "
                     "--rest-wavelength in Angstrom, e.g. 6562.8 for H-alpha)");
  const fs::path dir = fs::path(list_path).parent_path();
  std::vector<RawSpectrum> raws;
  std::string line;
  for (std::size_t ln = 1; std::getline(in, line); ++ln) {
    const auto w = fields(line);
    if (w.empty()) continue;
    const std::string at = list_path + ":" + std::to_string(ln);
    double phase = 0, width = 0;
    if (w.size() < 2 || !parse_double(w[1], phase))
      throw InputError(at + ": expected 'spectrum-file phase [phase-width]', got '" + line + "'");
    if (w.size() >= 3 && (!parse_double(w[2], width) || !(width >= 0) || width >= 1))
      throw InputError(at + ": phase width '" + w[2] + "' must be a number in [0, 1)");
    const fs::path file = fs::path(w[0]).is_absolute() ? fs::path(w[0]) : dir / w[0];
    RawSpectrum s = read_ascii_spectrum(file, w[0], at);
    s.phase = phase;
    s.width = width;
    s.where = at + " (" + w[0] + ")";
    raws.push_back(std::move(s));
  }
  if (raws.empty()) throw InputError(list_path + ": the list names no spectra");
  return detail::normalise_raw_spectra(std::move(raws), true, o.rest_wavelength_A, o, list_path);
}

}  // namespace sphdisc::observe
