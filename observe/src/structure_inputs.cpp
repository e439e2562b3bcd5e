// Inputs of the structure measurements besides the snapshot itself: the
// diagnostics CSV (accretion rate over time, Fig. 6) and scene values from the
// snapshot's /Parameters group (alpha_ss for Eq. 23).
#include <hdf5.h>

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
#include "sphdisc/observe/structure.hpp"
#include "sphdisc/snapshot_layout.hpp"

namespace sphdisc::observe {
namespace {

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  std::string t = s.substr(a, b - a);
  if (t.size() >= 2 && t.front() == '"' && t.back() == '"') t = t.substr(1, t.size() - 2);
  return t;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

AccretionHistory read_diagnostics(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": file: cannot be opened (expected the diagnostics CSV)");
  AccretionHistory h;
  h.source = path;
  std::string line;
  std::size_t line_no = 0;
  std::vector<std::string> header;
  // Header: the first line that is neither blank nor a '#' comment.
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    header = split_csv(t);
    break;
  }
  if (header.empty()) throw InputError(path + ": header: missing (expected a CSV header line)");
  const char* names[] = {"time", "accreted", "accretion_rate", "accretion_rate_g_s"};
  std::vector<double>* cols[] = {&h.time, &h.accreted, &h.accretion_rate, &h.accretion_rate_g_s};
  std::size_t index[4];
  for (int c = 0; c < 4; ++c) {
    auto it = std::find(header.begin(), header.end(), names[c]);
    if (it == header.end())
      throw InputError(path + ": column " + names[c] + ": missing from the header");
    index[c] = static_cast<std::size_t>(it - header.begin());
  }
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto cells = split_csv(t);
    for (int c = 0; c < 4; ++c) {
      const std::string where = path + ": line " + std::to_string(line_no) + ": column " + names[c];
      if (index[c] >= cells.size()) throw InputError(where + ": missing value (row too short)");
      const std::string& cell = cells[index[c]];
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || end == cell.c_str() || *end != '\0')
        throw InputError(where + ": expected a number, got '" + cell + "'");
      cols[c]->push_back(v);
    }
  }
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
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (H5Fis_hdf5(path.c_str()) <= 0) return false;
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  bool found = false;
  if (H5Lexists(f, layout::kParameters + 1, H5P_DEFAULT) > 0) {
    const hid_t g = H5Gopen2(f, layout::kParameters, H5P_DEFAULT);
    // Attribute names first (H5Aiterate2 exists in every HDF5 from 1.8 on).
    std::vector<std::string> names;
    if (g >= 0)
      H5Aiterate2(
          g, H5_INDEX_NAME, H5_ITER_NATIVE, nullptr,
          [](hid_t, const char* nm, const H5A_info_t*, void* op) -> herr_t {
            static_cast<std::vector<std::string>*>(op)->push_back(nm);
            return 0;
          },
          &names);
    {
      const std::string want = lower(key);
      for (std::size_t a = 0; a < names.size() && !found; ++a) {
        const hid_t at = H5Aopen(g, names[a].c_str(), H5P_DEFAULT);
        if (at < 0) continue;
        std::string name = names[a];
        const std::string n = lower(name);
        const bool match = n == want || (n.size() > want.size() &&
                                         n.compare(n.size() - want.size(), want.size(), want) == 0 &&
                                         (n[n.size() - want.size() - 1] == '.' ||
                                          n[n.size() - want.size() - 1] == '/'));
        if (match) {
          const hid_t type = H5Aget_type(at);
          const H5T_class_t cls = H5Tget_class(type);
          if (cls == H5T_FLOAT || cls == H5T_INTEGER) {
            double v = 0;
            const hid_t space = H5Aget_space(at);
            if (H5Sget_simple_extent_npoints(space) == 1 && H5Aread(at, H5T_NATIVE_DOUBLE, &v) >= 0) {
              char b[40];
              std::snprintf(b, sizeof b, "%.17g", v);
              value = b;
              found = true;
            }
            H5Sclose(space);
          } else if (cls == H5T_STRING) {
            std::string text;
            if (H5Tis_variable_str(type) > 0) {
              char* buf = nullptr;
              const hid_t mem = H5Tcopy(H5T_C_S1);
              H5Tset_size(mem, H5T_VARIABLE);
              if (H5Aread(at, mem, &buf) >= 0 && buf) {
                text = buf;
                const hid_t space = H5Aget_space(at);
                H5Dvlen_reclaim(mem, space, H5P_DEFAULT, &buf);
                H5Sclose(space);
              }
              H5Tclose(mem);
            } else {
              const std::size_t sz = H5Tget_size(type);
              std::string buf(sz, '\0');
              const hid_t mem = H5Tcopy(H5T_C_S1);
              H5Tset_size(mem, sz);
              if (H5Aread(at, mem, buf.data()) >= 0) text = buf.c_str();
              H5Tclose(mem);
            }
            value = trim(text);
            found = true;
          }
          H5Tclose(type);
        }
        H5Aclose(at);
      }
    }
    if (g >= 0) H5Gclose(g);
  }
  H5Fclose(f);
  return found;
}

bool read_snapshot_parameter(const std::string& path, const std::string& key, double& value) {
  std::string text;
  if (!read_snapshot_parameter_text(path, key, text)) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == text.c_str() || !trim(end).empty() || !std::isfinite(v)) return false;
  value = v;
  return true;
}

}  // namespace sphdisc::observe
