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
#include <vector>

#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"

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

}  // namespace sphdisc::detail
