// Internal to data/: HDF5 handles and typed reads with edac's error messages, shared by the
// D4RL and Minari readers.
#pragma once
#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "data/d4rl.h"

namespace edac::data::hdf5 {

// HDF5 prints its own error stack by default; we report our own messages instead.
inline void silence_hdf5() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

// Closes an HDF5 handle when it goes out of scope.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  Handle& operator=(Handle&&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

inline std::string dtype_name(hid_t type) {
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  switch (cls) {
    case H5T_FLOAT: return size == 4 ? "float32" : size == 8 ? "float64" : "float" + std::to_string(8 * size);
    case H5T_INTEGER:
      return std::string(H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") + std::to_string(8 * size);
    case H5T_ENUM: {
      // h5py stores numpy bools as an enum {FALSE = 0, TRUE = 1}.
      if (H5Tget_nmembers(type) == 2) {
        char* a = H5Tget_member_name(type, 0);
        char* b = H5Tget_member_name(type, 1);
        const bool is_bool = a && b && std::string(a) == "FALSE" && std::string(b) == "TRUE";
        H5free_memory(a);
        H5free_memory(b);
        if (is_bool) return "bool";
      }
      return "enum";
    }
    case H5T_STRING: return "string";
    default: return "other";
  }
}

struct Reader {
  std::string path;
  hid_t file;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw Error(path + ": " + key + ": " + what);
  }

  bool exists(const std::string& key) const {
    // Walk the path one link at a time: H5Lexists on "a/b" fails when "a" is missing.
    std::size_t pos = 0;
    while (true) {
      pos = key.find('/', pos + 1);
      const std::string prefix = key.substr(0, pos);
      if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
      if (pos == std::string::npos) return true;
    }
  }

  std::vector<std::uint64_t> shape(hid_t dataset) const {
    Handle space(H5Dget_space(dataset), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    std::vector<hsize_t> dims(rank > 0 ? rank : 0);
    if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    return {dims.begin(), dims.end()};
  }

  // Reads a numeric dataset as float32 (HDF5 converts float64 and integers on the way).
  std::vector<float> floats(const std::string& key, std::vector<std::uint64_t>& dims) const {
    Handle d(H5Dopen2(file, key.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.ok()) fail(key, "cannot open the dataset");
    Handle type(H5Dget_type(d.get()), H5Tclose);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls != H5T_FLOAT && cls != H5T_INTEGER)
      fail(key, "has dtype " + dtype_name(type.get()) + ", expected float32 or float64");
    dims = shape(d.get());
    std::uint64_t n = 1;
    for (auto x : dims) n *= x;
    if (n == 0) fail(key, "is empty");
    std::vector<float> out(n);
    if (H5Dread(d.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
      fail(key, "cannot be read (the file is truncated or corrupt)");
    return out;
  }

  // Reads a flag dataset (bool enum, integer or float) and checks every value is 0 or 1.
  std::vector<std::uint8_t> flags(const std::string& key, std::vector<std::uint64_t>& dims) const {
    Handle d(H5Dopen2(file, key.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.ok()) fail(key, "cannot open the dataset");
    Handle type(H5Dget_type(d.get()), H5Tclose);
    dims = shape(d.get());
    std::uint64_t n = 1;
    for (auto x : dims) n *= x;
    if (n == 0) fail(key, "is empty");
    std::vector<double> values(n);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls == H5T_ENUM) {
      // Enums do not convert to numbers; read the base integers as stored.
      Handle base(H5Tget_super(type.get()), H5Tclose);
      Handle native(H5Tget_native_type(base.get(), H5T_DIR_ASCEND), H5Tclose);
      const std::size_t size = H5Tget_size(native.get());
      const bool is_signed = H5Tget_sign(native.get()) != H5T_SGN_NONE;
      std::vector<unsigned char> raw(n * size);
      Handle mem(H5Tget_native_type(type.get(), H5T_DIR_ASCEND), H5Tclose);
      if (H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0)
        fail(key, "cannot be read (the file is truncated or corrupt)");
      for (std::uint64_t i = 0; i < n; ++i) {
        std::int64_t v = 0;
        if (size == 1) v = is_signed ? std::int64_t(reinterpret_cast<const std::int8_t*>(raw.data())[i]) : raw[i];
        else {
          std::uint64_t u = 0;
          std::memcpy(&u, raw.data() + i * size, std::min<std::size_t>(size, 8));
          v = static_cast<std::int64_t>(u);
        }
        values[i] = static_cast<double>(v);
      }
    } else if (cls == H5T_INTEGER || cls == H5T_FLOAT) {
      if (H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
        fail(key, "cannot be read (the file is truncated or corrupt)");
    } else {
      fail(key, "has dtype " + dtype_name(type.get()) + ", expected bool");
    }
    std::vector<std::uint8_t> out(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      if (values[i] != 0.0 && values[i] != 1.0)
        fail(key, "row " + std::to_string(i) + " holds " + std::to_string(values[i]) + "; flags must be boolean (0 or 1)");
      out[i] = values[i] != 0.0;
    }
    return out;
  }

  // A scalar dataset as text, or nullopt for non-scalars.
  std::optional<std::string> scalar_text(const std::string& key) const {
    Handle d(H5Dopen2(file, key.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.ok()) return std::nullopt;
    Handle type(H5Dget_type(d.get()), H5Tclose);
    Handle space(H5Dget_space(d.get()), H5Sclose);
    if (H5Sget_simple_extent_type(space.get()) != H5S_SCALAR) return std::nullopt;
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls == H5T_STRING) {
      if (H5Tis_variable_str(type.get()) > 0) {
        char* s = nullptr;
        Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
        H5Tset_size(mem.get(), H5T_VARIABLE);
        if (H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &s) < 0 || !s) return std::string();
        std::string out(s);
        H5free_memory(s);
        return out;
      }
      const std::size_t size = H5Tget_size(type.get());
      std::string out(size, '\0');
      if (H5Dread(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) return std::string();
      out.resize(std::strlen(out.c_str()));
      return out;
    }
    if (cls == H5T_INTEGER || cls == H5T_FLOAT) {
      double v = 0;
      if (H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v) < 0) return std::nullopt;
      char buf[64];
      std::snprintf(buf, sizeof(buf), cls == H5T_INTEGER ? "%.0f" : "%.17g", v);
      return std::string(buf);
    }
    return std::nullopt;
  }
};

struct WalkState {
  hid_t file;
  std::vector<ArrayInfo>* arrays;
  std::string prefix;
};

inline herr_t walk_link(hid_t group, const char* name, const H5L_info_t*, void* data) {
  auto* state = static_cast<WalkState*>(data);
  const std::string key = state->prefix.empty() ? name : state->prefix + "/" + name;
  Handle object(H5Oopen(group, name, H5P_DEFAULT), H5Oclose);
  if (!object.ok()) return 0;
  const H5I_type_t kind = H5Iget_type(object.get());
  if (kind == H5I_GROUP) {
    WalkState inner{state->file, state->arrays, key};
    H5Literate(object.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, walk_link, &inner);
  } else if (kind == H5I_DATASET) {
    ArrayInfo info;
    info.key = key;
    Handle type(H5Dget_type(object.get()), H5Tclose);
    info.dtype = dtype_name(type.get());
    Handle space(H5Dget_space(object.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank > 0) {
      std::vector<hsize_t> dims(rank);
      H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
      info.shape.assign(dims.begin(), dims.end());
    }
    state->arrays->push_back(info);
  }
  return 0;
}

}  // namespace edac::data::hdf5
