#pragma once
// cfitsio behind one RAII handle (internal to observe/src): every FITS file
// observe reads or writes is opened, closed and inspected here.
#include <fitsio.h>

#include <string>
#include <utility>
#include <vector>

namespace sphdisc::observe {

// cfitsio's text for a status code.
std::string fits_message(int status);

class FitsFile {
 public:
  enum class Syntax {
    kDiskFile,  // the name is a file name, nothing else (our products)
    kExtended,  // cfitsio's extended file names too: "f.fits[2]", "f.fits.gz" (observed data)
  };
  // Opens `path` read-only; InputError "PATH: file: cannot be opened as FITS
  // (cfitsio's reason)" when it cannot (`open_what` replaces "file: cannot be
  // opened as FITS" in the message when given).
  static FitsFile open(const std::string& path, Syntax syntax = Syntax::kDiskFile,
                       const std::string& open_what = "");
  // Opens `path` read-only, or returns an empty handle (no throw) and cfitsio's
  // status in *status.
  static FitsFile try_open(const std::string& path, Syntax syntax = Syntax::kDiskFile,
                           int* status = nullptr);
  // Creates a new file at `path` (the temporary name of an AtomicFile).
  // IoError "LABEL: cannot be written (create: reason)".
  static FitsFile create(const std::string& path, const std::string& label);

  FitsFile() = default;
  FitsFile(FitsFile&& o) noexcept : f_(std::exchange(o.f_, nullptr)), path_(std::move(o.path_)) {}
  FitsFile& operator=(FitsFile&& o) noexcept;
  FitsFile(const FitsFile&) = delete;
  FitsFile& operator=(const FitsFile&) = delete;
  ~FitsFile();

  explicit operator bool() const { return f_ != nullptr; }
  fitsfile* get() const { return f_; }
  const std::string& path() const { return path_; }
  // Closes now, returning cfitsio's status (0: fine): a writer's last flush.
  int close();

  // Keywords of the current HDU.
  enum class Key { kOk, kMissing, kBad };
  Key read_key(const char* key, double& value) const;  // kBad: present, not a number
  bool read_key(const char* key, std::string& value) const;  // trailing blanks removed

  int num_hdus() const;  // 0 when it cannot be read
  // Moves to HDU `h` (1-based); its type (IMAGE_HDU, ...), or -1 when it cannot be read.
  int move_to(int h) const;
  // The image HDUs with at least one axis, in file order: (HDU, NAXIS). Stops at
  // the first HDU that cannot be read; that HDU's number goes to *unreadable
  // and cfitsio's status to *status.
  std::vector<std::pair<int, int>> image_hdus(int* unreadable = nullptr, int* status = nullptr) const;
  // Moves to the binary table EXTNAME = name; false when there is none.
  bool move_to_table(const char* name) const;

  // Every HDU that carries CHECKSUM/DATASUM must match them (a file changed on
  // disk after it was written); HDUs without them (observed data) pass.
  // InputError "PATH: HDU h: DATASUM does not match ..." otherwise. Leaves the
  // file at HDU 1.
  void verify_checksums() const;

 private:
  fitsfile* f_ = nullptr;
  std::string path_;
};

}  // namespace sphdisc::observe
