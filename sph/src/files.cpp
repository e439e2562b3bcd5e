#include "sphdisc/files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sphdisc/error.hpp"

namespace sphdisc {

AtomicFile::AtomicFile(std::string final_path) : final_(std::move(final_path)) {
  static std::atomic<unsigned> counter{0};
  // pid and a counter: two processes, or two threads of one, never share a name.
  temp_ = final_ + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  std::error_code ec;
  std::filesystem::remove(temp_, ec);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  // fsync before the rename: a crash after it must not find the final name
  // pointing at unwritten blocks.
  const int fd = ::open(temp_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    throw IoError(final_ + ": cannot write (" + std::strerror(errno) + "; directory missing or unwritable?)");
  int err = ::fsync(fd) != 0 ? errno : 0;
  if (::close(fd) != 0 && !err) err = errno;
  if (err) throw IoError(final_ + ": write failed (" + std::strerror(err) + "; disk full?)");
  std::error_code ec;
  std::filesystem::rename(temp_, final_, ec);
  if (ec) throw IoError(final_ + ": cannot move the finished file into place: " + ec.message());
  committed_ = true;
}

void write_bytes_atomically(const std::string& path, const char* data, std::size_t n) {
  AtomicFile out(path);
  const int fd = ::open(out.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0)
    throw IoError(path + ": cannot write (" + std::strerror(errno) + "; directory missing or unwritable?)");
  std::size_t done = 0;
  int err = 0;
  while (done < n) {
    const ssize_t w = ::write(fd, data + done, n - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      err = w < 0 ? errno : ENOSPC;
      break;
    }
    done += static_cast<std::size_t>(w);
  }
  if (::close(fd) != 0 && !err) err = errno;
  if (err) throw IoError(path + ": write failed (" + std::strerror(err) + "; disk full?)");
  out.commit();
}

void write_file_atomically(const std::string& path, const std::string& text) {
  write_bytes_atomically(path, text.data(), text.size());
}

FileKind sniff_file_kind(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": file not found or unreadable");
  char sig[8] = {0};
  in.read(sig, 8);
  if (in.gcount() == 8 && std::memcmp(sig, "\x89HDF\r\n\x1a\n", 8) == 0) return FileKind::kHdf5;
  if (in.gcount() == 8 && std::memcmp(sig, "SIMPLE  ", 8) == 0) return FileKind::kFits;
  return FileKind::kText;
}

std::string trim_cell(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  std::string t = s.substr(a, b - a);
  if (t.size() >= 2 && t.front() == '"' && t.back() == '"') t = t.substr(1, t.size() - 2);
  return t;
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) out.push_back(trim_cell(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::size_t CsvTable::column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? npos : static_cast<std::size_t>(it - header.begin());
}

std::size_t CsvTable::require(const std::string& name) const {
  const std::size_t c = column(name);
  if (c == npos) throw InputError(path + ": column " + name + ": missing from the header");
  return c;
}

double CsvTable::number(std::size_t row, std::size_t col) const {
  const std::string where = path + ": line " + std::to_string(line[row]) + ": column " +
                            (col < header.size() ? header[col] : std::to_string(col + 1));
  if (col >= rows[row].size()) throw InputError(where + ": missing value (row too short)");
  const std::string& cell = rows[row][col];
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (cell.empty() || end == cell.c_str() || *end != '\0')
    throw InputError(where + ": expected a number, got '" + cell + "'");
  return v;
}

CsvTable read_csv(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": file: cannot be opened (expected " + what + ")");
  CsvTable t;
  t.path = path;
  std::string line;
  bool have_header = false;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string s = trim_cell(line);
    if (s.empty()) continue;
    if (s[0] == '#') {
      t.comments.push_back(line);
      continue;
    }
    if (!have_header) {
      t.header = split_csv_line(s);
      have_header = true;
      continue;
    }
    t.rows.push_back(split_csv_line(s));
    t.line.push_back(n);
  }
  if (!have_header) throw InputError(path + ": header: missing (expected a CSV header line)");
  return t;
}

}  // namespace sphdisc
