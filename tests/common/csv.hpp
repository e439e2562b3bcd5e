#pragma once
// A CSV file as rows of cells (the header first), for the tests that read the
// apps' tables: the library's reader (sphdisc/files.hpp), so the tests read
// the files by the same rules as the code does.
#include <filesystem>
#include <string>
#include <vector>

#include "sphdisc/files.hpp"

namespace test {

inline std::vector<std::vector<std::string>> read_csv(const std::filesystem::path& p) {
  const sphdisc::CsvTable t = sphdisc::read_csv(p.string());
  std::vector<std::vector<std::string>> rows{t.header};
  rows.insert(rows.end(), t.rows.begin(), t.rows.end());
  return rows;
}

// The rows after the header, every cell read as a number.
inline std::vector<std::vector<double>> read_csv_numbers(const std::filesystem::path& p) {
  const sphdisc::CsvTable t = sphdisc::read_csv(p.string());
  std::vector<std::vector<double>> rows;
  for (const auto& cells : t.rows) {
    std::vector<double> r;
    for (const auto& c : cells) r.push_back(std::stod(c));
    rows.push_back(r);
  }
  return rows;
}

}  // namespace test
