// The RAII wrapper over cfitsio's fitsfile (fits_file.hpp): every FITS file
// observe opens, reads or creates goes through it.
#include "fits_file.hpp"

#include <fitsio.h>

#include <string>
#include <utility>
#include <vector>

#include "sphdisc/error.hpp"

namespace sphdisc::observe {

std::string fits_message(int status) {
  char text[FLEN_STATUS] = {0};
  fits_get_errstatus(status, text);
  return text;
}

FitsFile FitsFile::try_open(const std::string& path, Syntax syntax, int* status) {
  FitsFile r;
  r.path_ = path;
  int st = 0;
  if (syntax == Syntax::kDiskFile) fits_open_diskfile(&r.f_, path.c_str(), READONLY, &st);
  else fits_open_file(&r.f_, path.c_str(), READONLY, &st);
  if (st) r.f_ = nullptr;  // cfitsio has freed what it allocated
  if (status) *status = st;
  return r;
}

FitsFile FitsFile::open(const std::string& path, Syntax syntax, const std::string& open_what) {
  int st = 0;
  FitsFile r = try_open(path, syntax, &st);
  if (!r)
    throw InputError(path + ": " + (open_what.empty() ? "file: cannot be opened as FITS" : open_what) +
                     " (" + fits_message(st) + ")");
  return r;
}

FitsFile FitsFile::create(const std::string& path, const std::string& label) {
  FitsFile r;
  r.path_ = path;
  int st = 0;
  fits_create_diskfile(&r.f_, path.c_str(), &st);
  if (st) {
    r.f_ = nullptr;
    throw IoError(label + ": cannot be written (create: " + fits_message(st) + ")");
  }
  return r;
}

FitsFile& FitsFile::operator=(FitsFile&& o) noexcept {
  if (this != &o) {
    close();
    f_ = std::exchange(o.f_, nullptr);
    path_ = std::move(o.path_);
  }
  return *this;
}

FitsFile::~FitsFile() { close(); }

int FitsFile::close() {
  int st = 0;
  if (f_) fits_close_file(f_, &st);
  f_ = nullptr;
  return st;
}

FitsFile::Key FitsFile::read_key(const char* key, double& value) const {
  int st = 0;
  double v = value;
  fits_read_key(f_, TDOUBLE, key, &v, nullptr, &st);
  if (st == KEY_NO_EXIST) return Key::kMissing;
  if (st) return Key::kBad;
  value = v;
  return Key::kOk;
}

bool FitsFile::read_key(const char* key, std::string& value) const {
  char v[FLEN_VALUE] = {0};
  int st = 0;
  fits_read_key_str(f_, key, v, nullptr, &st);
  if (st) return false;
  value = v;
  while (!value.empty() && value.back() == ' ') value.pop_back();
  return true;
}

int FitsFile::num_hdus() const {
  int n = 0, st = 0;
  fits_get_num_hdus(f_, &n, &st);
  return st ? 0 : n;
}

int FitsFile::move_to(int h) const {
  int type = 0, st = 0;
  fits_movabs_hdu(f_, h, &type, &st);
  return st ? -1 : type;
}

std::vector<std::pair<int, int>> FitsFile::image_hdus(int* unreadable, int* status) const {
  std::vector<std::pair<int, int>> out;
  if (unreadable) *unreadable = 0;
  if (status) *status = 0;
  const int n = num_hdus();
  for (int h = 1; h <= n; ++h) {
    int type = 0, naxis = 0, st = 0;
    fits_movabs_hdu(f_, h, &type, &st);
    if (!st && type == IMAGE_HDU) fits_get_img_dim(f_, &naxis, &st);
    if (st) {
      if (unreadable) *unreadable = h;
      if (status) *status = st;
      break;
    }
    if (type == IMAGE_HDU && naxis > 0) out.push_back({h, naxis});
  }
  return out;
}

bool FitsFile::move_to_table(const char* name) const {
  int st = 0;
  fits_movnam_hdu(f_, BINARY_TBL, const_cast<char*>(name), 0, &st);
  return st == 0;
}

void FitsFile::verify_checksums() const {
  const int n = num_hdus();
  for (int h = 1; h <= n; ++h) {
    int data_ok = 0, hdu_ok = 0, st = 0;
    if (move_to(h) < 0) break;
    if (fits_verify_chksum(f_, &data_ok, &hdu_ok, &st)) break;
    if (data_ok < 0 || hdu_ok < 0)
      throw InputError(path_ + ": HDU " + std::to_string(h) + ": " +
                       (data_ok < 0 ? "DATASUM" : "CHECKSUM") +
                       " does not match the data (file corrupted after writing)");
  }
  move_to(1);
}

}  // namespace sphdisc::observe
