#pragma once
// The HDF5 C API behind RAII handles, shared by sph and observe (not part of
// either library's public API: linked privately through sphdisc_internal).
// Every call returns HDF5's own status or a Handle that may be invalid; the
// caller turns a failure into its one-line error naming the file and object.
#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace sphdisc::h5 {

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, -1);
      close_ = o.close_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }

  hid_t id() const { return id_; }
  bool valid() const { return id_ >= 0; }
  explicit operator bool() const { return valid(); }
  // Gives up ownership (for a function that closes the object itself).
  hid_t release() { return std::exchange(id_, -1); }
  // Closes now; HDF5's status (negative: the close, i.e. a flush, failed).
  herr_t reset() {
    const herr_t s = (id_ >= 0 && close_) ? close_(id_) : 0;
    id_ = -1;
    return s;
  }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// HDF5 prints its error stack to stderr unless told not to; our messages say it.
inline void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

template <class T>
hid_t native_type();
template <>
inline hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <>
inline hid_t native_type<std::uint64_t>() { return H5T_NATIVE_UINT64; }
template <>
inline hid_t native_type<unsigned int>() { return H5T_NATIVE_UINT; }
template <>
inline hid_t native_type<int>() { return H5T_NATIVE_INT; }

// ---- opening -----------------------------------------------------------------
inline bool is_hdf5(const std::string& path) { return H5Fis_hdf5(path.c_str()) > 0; }
inline Handle open_file(const std::string& path) {
  return {H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
}
// name: a link below loc ("/Header" from a file works too).
inline bool exists(hid_t loc, const char* name) {
  if (name[0] == '/' && name[1] != '\0') ++name;
  return H5Lexists(loc, name, H5P_DEFAULT) > 0;
}
inline Handle open_group(hid_t loc, const char* name) { return {H5Gopen2(loc, name, H5P_DEFAULT), H5Gclose}; }
inline Handle create_group(hid_t loc, const char* name) {
  return {H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose};
}
inline Handle open_dataset(hid_t loc, const char* name) { return {H5Dopen2(loc, name, H5P_DEFAULT), H5Dclose}; }
inline bool has_attribute(hid_t obj, const char* name) { return H5Aexists(obj, name) > 0; }
inline Handle open_attribute(hid_t obj, const char* name) { return {H5Aopen(obj, name, H5P_DEFAULT), H5Aclose}; }

// ---- inspecting --------------------------------------------------------------
// Class of an attribute's or dataset's type (H5T_FLOAT, H5T_INTEGER, H5T_STRING, ...).
inline H5T_class_t attribute_class(hid_t attr) {
  const Handle t(H5Aget_type(attr), H5Tclose);
  return t ? H5Tget_class(t.id()) : H5T_NO_CLASS;
}
inline H5T_class_t dataset_class(hid_t dset) {
  const Handle t(H5Dget_type(dset), H5Tclose);
  return t ? H5Tget_class(t.id()) : H5T_NO_CLASS;
}
inline bool is_numeric(H5T_class_t c) { return c == H5T_FLOAT || c == H5T_INTEGER; }
inline hssize_t attribute_points(hid_t attr) {
  const Handle s(H5Aget_space(attr), H5Sclose);
  return s ? H5Sget_simple_extent_npoints(s.id()) : -1;
}
// Rank and the first two dimensions of a dataset (rank -1: unreadable).
struct Shape {
  int rank = -1;
  hsize_t dims[2] = {0, 0};
};
inline Shape dataset_shape(hid_t dset) {
  Shape sh;
  const Handle s(H5Dget_space(dset), H5Sclose);
  if (!s) return sh;
  sh.rank = H5Sget_simple_extent_ndims(s.id());
  if (sh.rank < 1 || sh.rank > 2) return sh;
  H5Sget_simple_extent_dims(s.id(), sh.dims, nullptr);
  return sh;
}
inline std::vector<std::string> attribute_names(hid_t obj) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  H5Aiterate2(
      obj, H5_INDEX_NAME, H5_ITER_NATIVE, &idx,
      [](hid_t, const char* nm, const H5A_info_t*, void* op) -> herr_t {
        static_cast<std::vector<std::string>*>(op)->push_back(nm);
        return 0;
      },
      &names);
  return names;
}

// ---- reading -----------------------------------------------------------------
// All of an attribute's values converted to T (HDF5 converts numeric types).
template <class T>
herr_t read_attribute(hid_t attr, std::vector<T>& v) {
  const hssize_t n = attribute_points(attr);
  if (n < 0) return -1;
  v.assign(static_cast<std::size_t>(n), T{});
  return n == 0 ? 0 : H5Aread(attr, native_type<T>(), v.data());
}
// A one-value attribute as text: a string (fixed or variable length) as it is,
// a number printed with %.17g. False when it is neither, or not one value.
inline bool attribute_text(hid_t obj, const char* name, std::string& out) {
  const Handle a = open_attribute(obj, name);
  if (!a || attribute_points(a.id()) != 1) return false;
  const Handle type(H5Aget_type(a.id()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.id());
  if (is_numeric(cls)) {
    double v = 0;
    if (H5Aread(a.id(), H5T_NATIVE_DOUBLE, &v) < 0) return false;
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    out = b;
    return true;
  }
  if (cls != H5T_STRING) return false;
  const Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  if (H5Tis_variable_str(type.id()) > 0) {
    char* p = nullptr;
    H5Tset_size(mem.id(), H5T_VARIABLE);
    if (H5Aread(a.id(), mem.id(), &p) < 0 || !p) return false;
    out = p;
    H5free_memory(p);
    return true;
  }
  const std::size_t n = H5Tget_size(type.id());
  H5Tset_size(mem.id(), n + 1);  // room for the terminating NUL of a space-padded string
  std::vector<char> buf(n + 1, '\0');
  if (H5Aread(a.id(), mem.id(), buf.data()) < 0) return false;
  out = buf.data();
  return true;
}
// Every attribute of obj that attribute_text can read, by name.
inline std::map<std::string, std::string> attributes_text(hid_t obj) {
  std::map<std::string, std::string> out;
  for (const auto& n : attribute_names(obj)) {
    std::string v;
    if (attribute_text(obj, n.c_str(), v)) out[n] = v;
  }
  return out;
}
// The whole dataset converted to T (rows x cols values).
template <class T>
herr_t read_dataset(hid_t dset, std::vector<T>& v) {
  return v.empty() ? 0 : H5Dread(dset, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
}

// ---- writing -----------------------------------------------------------------
// Scalar (one value) or one-dimensional numeric attributes.
template <class T>
herr_t write_attribute(hid_t obj, const char* name, const T& v) {
  const Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  const Handle a(H5Acreate2(obj, name, native_type<T>(), space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  return a ? H5Awrite(a.id(), native_type<T>(), &v) : -1;
}
template <class T>
herr_t write_attribute(hid_t obj, const char* name, const std::vector<T>& v) {
  const hsize_t n = v.size();
  const Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  const Handle a(H5Acreate2(obj, name, native_type<T>(), space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  return a ? H5Awrite(a.id(), native_type<T>(), v.data()) : -1;
}
// A fixed-length string attribute of max(1, size) bytes. H5T_STR_NULLPAD keeps
// every byte, embedded NULs included; H5T_STR_NULLTERM is what C readers expect.
inline herr_t write_attribute(hid_t obj, const char* name, const std::string& v,
                              H5T_str_t pad = H5T_STR_NULLTERM) {
  const Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.id(), std::max<std::size_t>(1, v.size()));
  H5Tset_strpad(type.id(), pad);
  const Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  const Handle a(H5Acreate2(obj, name, type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const std::string buf = v.empty() ? std::string(1, '\0') : v;
  return a ? H5Awrite(a.id(), type.id(), buf.data()) : -1;
}
// A rows x cols dataset (1-D when cols == 1), chunked with the Fletcher32
// checksum filter (verified by HDF5 on every read). Returns the open dataset
// (for its attributes); invalid, with *status < 0, on failure.
template <class T>
Handle write_dataset(hid_t loc, const char* name, const T* data, hsize_t rows, hsize_t cols,
                     herr_t* status) {
  const hsize_t dims[2] = {rows, cols};
  const int rank = cols == 1 ? 1 : 2;
  const Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
  const Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  herr_t s = 0;
  if (rows > 0) {
    const hsize_t chunk[2] = {std::min<hsize_t>(rows, 65536), cols};
    if (H5Pset_chunk(plist.id(), rank, chunk) < 0 || H5Pset_fletcher32(plist.id()) < 0) s = -1;
  }
  Handle d(H5Dcreate2(loc, name, native_type<T>(), space.id(), H5P_DEFAULT, plist.id(), H5P_DEFAULT),
           H5Dclose);
  if (!d) s = -1;
  if (s >= 0 && rows > 0) s = H5Dwrite(d.id(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  *status = s;
  return d;
}

}  // namespace sphdisc::h5
