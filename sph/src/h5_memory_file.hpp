#pragma once
// HDF5 files built in memory and written to disk by us (internal to sph/src).
//
// Why: HDF5 1.10 writing straight to a disk that fills up fails H5Fflush and
// H5Fclose, leaves the file half-open in its ID table, and then crashes in its
// atexit handler (H5F__close_cb): a segfault after our clear error message.
// With the core driver (no backing store) HDF5 never touches the disk; the
// finished image is written by write_bytes_atomically (files.hpp: write(2) to a
// temporary name, fsync, rename), so every disk error is one IoError naming the
// file and a final name never holds a partial file.
#include <hdf5.h>

#include <string>
#include <utility>
#include <vector>

#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"
#include "sphdisc/internal/h5.hpp"

namespace sphdisc::detail {

inline hid_t create_memory_h5(const std::string& label) {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fapl_core(fapl, 1 << 20, 0);
  const hid_t f = H5Fcreate(label.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  return f;
}

// Flushes the in-memory file `f`, closes it and writes its image to `path`.
inline void commit_memory_h5(hid_t f, const std::string& path) {
  std::vector<char> image;
  bool ok = H5Fflush(f, H5F_SCOPE_GLOBAL) >= 0;
  const ssize_t n = ok ? H5Fget_file_image(f, nullptr, 0) : -1;
  if (n > 0) {
    image.resize(static_cast<std::size_t>(n));
    ok = H5Fget_file_image(f, image.data(), image.size()) == n;
  } else {
    ok = false;
  }
  H5Fclose(f);
  if (!ok) throw IoError(path + ": HDF5 could not build the file image (out of memory?)");
  write_bytes_atomically(path, image.data(), image.size());
}

// A file built in memory (above) through the h5 wrapper, every write checked:
// a failure is one IoError "PATH: <kind> write failed (WHAT): disk full or
// unwritable?". commit() writes it to PATH.
class MemoryH5 {
 public:
  MemoryH5(std::string path, std::string kind) : path_(std::move(path)), kind_(std::move(kind)) {
    h5::quiet();
    file_ = h5::Handle(create_memory_h5(path_), H5Fclose);
    if (!file_) throw IoError(path_ + ": cannot create " + kind_ + " file in memory");
  }
  hid_t id() const { return file_.id(); }

  void ok(herr_t status, const std::string& what) const {
    if (status < 0) throw IoError(path_ + ": " + kind_ + " write failed (" + what + "): disk full or unwritable?");
  }
  h5::Handle group(hid_t loc, const char* name) const {
    h5::Handle g = h5::create_group(loc, name);
    ok(g ? 0 : -1, name);
    return g;
  }
  // A scalar or 1-D numeric attribute, or a fixed-length string (h5.hpp).
  template <class T>
  void attribute(hid_t obj, const char* name, const T& v) const {
    ok(h5::write_attribute(obj, name, v), name);
  }
  void attribute(hid_t obj, const char* name, const std::string& v, H5T_str_t pad = H5T_STR_NULLTERM) const {
    ok(h5::write_attribute(obj, name, v, pad), name);
  }
  // rows x cols values, chunked with the Fletcher32 checksum (h5::write_dataset);
  // the open dataset, for its attributes.
  template <class T>
  h5::Handle dataset(hid_t loc, const char* name, const T* data, hsize_t rows, hsize_t cols) const {
    herr_t s = 0;
    h5::Handle d = h5::write_dataset(loc, name, data, rows, cols, &s);
    ok(s, name);
    return d;
  }

  void commit() { commit_memory_h5(file_.release(), path_); }

 private:
  std::string path_, kind_;
  h5::Handle file_;
};

}  // namespace sphdisc::detail
