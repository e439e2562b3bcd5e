// Inputs of the structure measurements besides the snapshot itself: the
// diagnostics CSV (accretion rate over time, Fig. 6) and scene values from the
// snapshot's /Parameters group (alpha_ss for Eq. 23).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"
#include "sphdisc/internal/h5.hpp"
#include "sphdisc/observe/structure.hpp"
#include "sphdisc/snapshot_layout.hpp"

namespace sphdisc::observe {
namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

AccretionHistory read_diagnostics(const std::string& path) {
  const CsvTable t = read_csv(path, "the diagnostics CSV");
  AccretionHistory h;
  h.source = path;
  const char* names[] = {"time", "accreted", "accretion_rate", "accretion_rate_g_s"};
  std::vector<double>* cols[] = {&h.time, &h.accreted, &h.accretion_rate, &h.accretion_rate_g_s};
  std::size_t index[4];
  for (int c = 0; c < 4; ++c) index[c] = t.require(names[c]);
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    for (int c = 0; c < 4; ++c) cols[c]->push_back(t.number(r, index[c]));
  for (std::size_t i = 1; i < h.time.size(); ++i)
    if (!(h.time[i] >= h.time[i - 1]))
      throw InputError(path + ": column time: expected non-decreasing times (row " +
                       std::to_string(i + 1) + ")");
  return h;
}

AccretionSummary summarise_accretion(const AccretionHistory& h, double snapshot_time) {
  AccretionSummary a;
  a.source = h.source;
  if (h.time.empty()) return a;
  a.present = true;
  // The row at the snapshot: the last one not later than it (times written by the
  // simulation and the snapshot's own may differ by rounding, hence the slack).
  std::size_t k = 0;
  const double slack = 1e-9 * std::max(1.0, std::abs(snapshot_time));
  for (std::size_t i = 0; i < h.time.size(); ++i)
    if (h.time[i] <= snapshot_time + slack) k = i;
  if (h.time[0] > snapshot_time + slack) k = 0;
  a.time = h.time[k];
  a.accreted = h.accreted[k];
  a.rate = h.accretion_rate[k];
  a.rate_g_s = h.accretion_rate_g_s[k];
  // Mean over the last orbital period (2 pi) ending at that row: the rate is noisy
  // (whole particles, Fig. 6), a period's mean is the number to compare.
  const double t0 = a.time - 2 * std::numbers::pi;
  double s = 0, sg = 0;
  std::size_t n = 0;
  double first = a.time;
  for (std::size_t i = 0; i <= k; ++i)
    if (h.time[i] >= t0) {
      s += h.accretion_rate[i];
      sg += h.accretion_rate_g_s[i];
      ++n;
      first = std::min(first, h.time[i]);
    }
  a.window = a.time - first;
  a.mean_rate = s / n;
  a.mean_rate_g_s = sg / n;
  return a;
}

bool read_snapshot_parameter_text(const std::string& path, const std::string& key, std::string& value) {
  h5::quiet();
  if (!h5::is_hdf5(path)) return false;
  const h5::Handle f = h5::open_file(path);
  if (!f || !h5::exists(f.id(), layout::kParameters)) return false;
  const h5::Handle g = h5::open_group(f.id(), layout::kParameters);
  if (!g) return false;
  // The key itself, or a dotted / slashed name ending in it ("viscosity.alpha_ss").
  const std::string want = lower(key);
  for (const auto& [name, text] : h5::attributes_text(g.id())) {
    const std::string n = lower(name);
    const bool match = n == want || (n.size() > want.size() &&
                                     n.compare(n.size() - want.size(), want.size(), want) == 0 &&
                                     (n[n.size() - want.size() - 1] == '.' ||
                                      n[n.size() - want.size() - 1] == '/'));
    if (match) {
      value = trim_cell(text);
      return true;
    }
  }
  return false;
}

bool read_snapshot_parameter(const std::string& path, const std::string& key, double& value) {
  std::string text;
  if (!read_snapshot_parameter_text(path, key, text)) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == text.c_str() || !trim_cell(end).empty() || !std::isfinite(v)) return false;
  value = v;
  return true;
}

}  // namespace sphdisc::observe
