#pragma once
// File helpers every library and app uses: atomic writes, the kind of a file
// from its first bytes, CSV tables. One of each, here in the lowest library.
#include <cstddef>
#include <string>
#include <vector>

namespace sphdisc {

// ---- atomic writes ---------------------------------------------------------
// A file is written under a temporary name in the same directory (so that
// rename(2) is atomic: no cross-device copy), flushed to disk (fsync) and
// renamed onto its final name only when complete: a final name never holds a
// partial file, a crash or an error leaves nothing, or the old file. The
// temporary name is "FINAL.tmp.<pid>.<n>": it never ends like a product
// (".fits", ".csv"), and a run's stale ones are recognisable by ".tmp.".

// For writers that open the file by name themselves (cfitsio, libpng): write
// to temp_path(), then commit(). The destructor removes the temporary file
// unless commit() succeeded.
class AtomicFile {
 public:
  explicit AtomicFile(std::string final_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& temp_path() const { return temp_; }
  const std::string& final_path() const { return final_; }
  // fsync(temp), then rename(temp, final). IoError naming the final file.
  void commit();

 private:
  std::string final_, temp_;
  bool committed_ = false;
};

// Writes `n` bytes (or `text`) to `path` atomically. IoError naming `path`
// and why ("directory missing or unwritable?", "disk full?") on any failure.
void write_bytes_atomically(const std::string& path, const char* data, std::size_t n);
void write_file_atomically(const std::string& path, const std::string& text);

// ---- what a file is --------------------------------------------------------
enum class FileKind {
  kHdf5,  // the 8-byte HDF5 signature "\x89HDF\r\n\x1a\n" at offset 0
  kFits,  // a FITS primary header: the file starts with the card "SIMPLE  ="
  kText,  // anything else (an ASCII list, a CSV, ...)
};
// From the first bytes. IoError-free: InputError "PATH: file not found or
// unreadable" when it cannot be opened.
FileKind sniff_file_kind(const std::string& path);

// ---- CSV tables ------------------------------------------------------------
// A CSV file with a header line. Blank lines and lines starting with '#'
// (after leading blanks) are skipped (the '#' lines are kept in `comments`);
// a trailing '\r' is dropped; cells are trimmed of blanks and of one pair of
// enclosing double quotes; a trailing comma is one more (empty) cell.
struct CsvTable {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::size_t> line;      // line number (1-based) of each row
  std::vector<std::string> comments;  // the '#' lines, in order, as they are
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  // Index of column `name` in the header, or npos.
  std::size_t column(const std::string& name) const;
  // Index of column `name`; InputError "PATH: column NAME: missing from the header".
  std::size_t require(const std::string& name) const;
  // Cell (row, col) as a number; InputError "PATH: line L: column NAME:
  // missing value (row too short)" or "...: expected a number, got 'X'".
  double number(std::size_t row, std::size_t col) const;
};
// Reads `path`; `what` names what was expected in the messages ("the
// diagnostics CSV"). InputError "PATH: file: cannot be opened (expected WHAT)"
// or "PATH: header: missing (expected a CSV header line)".
CsvTable read_csv(const std::string& path, const std::string& what = "a CSV file");
// One CSV line split into trimmed cells (the rules above).
std::vector<std::string> split_csv_line(const std::string& line);
// A cell's or a value's text without blanks at either end, then without one
// pair of enclosing double quotes.
std::string trim_cell(const std::string& s);

}  // namespace sphdisc
