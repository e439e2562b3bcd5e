#pragma once
// The JSON files sphdisc writes (a run's run.json record; compare.json and a
// tomogram's OUT.json summaries), with nlohmann-json: keys in the order
// written, text escaped by the library. Shared by sph and observe through
// sphdisc_internal, as h5.hpp is.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "sphdisc/files.hpp"

namespace sphdisc {

using Json = nlohmann::ordered_json;

// A measured number: null where it is not finite (JSON has neither NaN nor
// Inf), else rounded to 10 significant digits, the precision these summaries
// have always carried (chi^2 and correlations mean nothing beyond it).
inline Json json_number(double v) {
  if (!std::isfinite(v)) return nullptr;
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return std::strtod(b, nullptr);
}

// The text of `j` (2-space indent, one trailing newline; bytes that are not
// UTF-8, as in an odd file name, become U+FFFD), written to `path` atomically.
// Returns the text.
inline std::string write_json_file(const std::string& path, const Json& j) {
  const std::string text = j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  write_file_atomically(path, text);
  return text;
}

}  // namespace sphdisc
