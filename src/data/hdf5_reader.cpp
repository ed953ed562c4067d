#include "data/hdf5_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>

namespace edac::data::hdf5 {
namespace {

// Refuses every external link HDF5 would otherwise open on our behalf (a soft link or path
// leading through one): edac reads only the data stored in the file it was given.
herr_t refuse_external_link(const char*, const char*, const char*, const char*, unsigned*, hid_t, void*) {
  return -1;
}

}  // namespace

Reader::Reader(const std::string& file_path)
    : path(file_path), budget_(memory_budget(file_path)), file_(open_file(file_path), H5Fclose),
      lapl_(H5Pcreate(H5P_LINK_ACCESS), H5Pclose) {
  if (!lapl_.ok() || H5Pset_elink_cb(lapl_.get(), refuse_external_link, nullptr) < 0)
    throw Error(path + ": cannot set up HDF5 link access" + cause_suffix());
  hsize_t size = 0;
  if (H5Fget_filesize(file_.get(), &size) < 0) throw Error(path + ": cannot get its size" + cause_suffix());
  file_size_ = size;
}

void Reader::fail(const std::string& key, const std::string& what) const {
  std::string message = path;
  message += ": ";
  message += key;
  message += ": ";
  message += what;
  throw Error(message);
}

bool Reader::exists(const std::string& key) const {
  std::size_t pos = 0;
  while (true) {
    pos = key.find('/', pos + 1);
    const std::string prefix = key.substr(0, pos);
    if (H5Lexists(file_.get(), prefix.c_str(), lapl_.get()) <= 0) return false;
    H5L_info_t link;
    if (H5Lget_info(file_.get(), prefix.c_str(), &link, lapl_.get()) < 0) return false;
    if (link.type == H5L_TYPE_EXTERNAL)
      fail(prefix, "is an external link to " + external_target(prefix, link) +
                       "; edac reads only data stored in the file itself");
    if (pos == std::string::npos) return true;
  }
}

Handle Reader::open_group(const std::string& key) const {
  Handle object = open_object(key);
  const H5I_type_t kind = H5Iget_type(object.get());
  if (kind == H5I_DATASET) fail(key, "is a dataset, not a group");
  if (kind != H5I_GROUP) fail(key, "is not a group");
  return object;
}

Handle Reader::open_dataset(const std::string& key) const {
  Handle object = open_object(key);
  const H5I_type_t kind = H5Iget_type(object.get());
  if (kind == H5I_GROUP) fail(key, "is a group, not a dataset");
  if (kind != H5I_DATASET) fail(key, "is not a dataset");
  return object;
}

std::vector<float> Reader::floats(const std::string& key, std::vector<std::uint64_t>& dims) {
  Handle d = open_dataset(key);
  Handle type(H5Dget_type(d.get()), H5Tclose);
  if (!type.ok()) fail(key, "has an unreadable datatype" + cause_suffix());
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER)
    fail(key, "has dtype " + dtype_name(type.get()) + ", expected float32 or float64");
  const std::uint64_t n = element_count(key, d.get(), dims);
  if (n == 0) fail(key, "is empty");
  check_storage(key, d.get(), type.get(), dims, n, sizeof(float));
  std::vector<float> out(n);
  const bool exactly_float32 = H5Tequal(type.get(), H5T_IEEE_F32LE) > 0 || H5Tequal(type.get(), H5T_IEEE_F32BE) > 0;
  if (cls == H5T_INTEGER || exactly_float32) {
    if (H5Dread(d.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) fail(key, read_failure());
  } else {
    read_as_float32(key, d.get(), dims, n, out.data());
  }
  return out;
}

std::vector<std::uint8_t> Reader::flags(const std::string& key, std::vector<std::uint64_t>& dims) {
  Handle d = open_dataset(key);
  Handle type(H5Dget_type(d.get()), H5Tclose);
  if (!type.ok()) fail(key, "has an unreadable datatype" + cause_suffix());
  const std::uint64_t n = element_count(key, d.get(), dims);
  if (n == 0) fail(key, "is empty");
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_ENUM && cls != H5T_INTEGER && cls != H5T_FLOAT)
    fail(key, "has dtype " + dtype_name(type.get()) + ", expected bool");
  // In memory: the values as float64, the flags, and for enums the raw integers.
  const std::size_t enum_size = cls == H5T_ENUM ? H5Tget_size(type.get()) : 0;
  check_storage(key, d.get(), type.get(), dims, n, sizeof(double) + 1 + enum_size);
  std::vector<double> values(n);
  if (cls == H5T_ENUM) {
    // Enums do not convert to numbers; read the base integers as stored.
    Handle base(H5Tget_super(type.get()), H5Tclose);
    Handle native(H5Tget_native_type(base.get(), H5T_DIR_ASCEND), H5Tclose);
    Handle mem(H5Tget_native_type(type.get(), H5T_DIR_ASCEND), H5Tclose);
    if (!base.ok() || !native.ok() || !mem.ok()) fail(key, "has an unreadable enum type" + cause_suffix());
    const std::size_t size = H5Tget_size(native.get());
    const std::size_t mem_size = H5Tget_size(mem.get());
    if (size == 0 || size > 8 || mem_size != size) fail(key, "has an enum of " + std::to_string(size) + "-byte integers, expected bool");
    const bool is_signed = H5Tget_sign(native.get()) != H5T_SGN_NONE;
    std::vector<unsigned char> raw(n * size);
    if (H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0) fail(key, read_failure());
    for (std::uint64_t i = 0; i < n; ++i) {
      std::int64_t v = 0;
      if (size == 1) {
        v = is_signed ? std::int64_t(reinterpret_cast<const std::int8_t*>(raw.data())[i]) : raw[i];
      } else {
        std::uint64_t u = 0;
        std::memcpy(&u, raw.data() + i * size, size);
        v = static_cast<std::int64_t>(u);
      }
      values[i] = static_cast<double>(v);
    }
  } else {
    if (H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) fail(key, read_failure());
  }
  std::vector<std::uint8_t> out(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    if (values[i] != 0.0 && values[i] != 1.0)
      fail(key, "row " + std::to_string(i) + " holds " + std::to_string(values[i]) + "; flags must be boolean (0 or 1)");
    out[i] = values[i] != 0.0;
  }
  return out;
}

std::optional<std::string> Reader::scalar_text(const std::string& key) {
  Handle d(H5Oopen(file_.get(), key.c_str(), lapl_.get()), H5Oclose);
  if (!d.ok() || H5Iget_type(d.get()) != H5I_DATASET) return std::nullopt;
  Handle type(H5Dget_type(d.get()), H5Tclose);
  Handle space(H5Dget_space(d.get()), H5Sclose);
  if (!type.ok() || !space.ok() || H5Sget_simple_extent_type(space.get()) != H5S_SCALAR) return std::nullopt;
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
    check_storage(key, d.get(), type.get(), {}, 1, size);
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

void Reader::charge(const std::string& key, const std::string& what, std::uint64_t bytes) {
  if (bytes > budget_ || used_ > budget_ - bytes) {
    std::string message = what;
    message += " needing ";
    message += std::to_string(bytes);
    message += " bytes in memory, which with the ";
    message += std::to_string(used_);
    message += " bytes read before exceeds the limit of ";
    message += std::to_string(budget_);
    message += " bytes (set EDAC_MAX_DATASET_BYTES to allow more)";
    fail(key, message);
  }
  used_ += bytes;
}

std::vector<ArrayInfo> Reader::list_arrays() const {
  Walk walk{this, {}, {}, "", 0, ""};
  Handle root(H5Oopen(file_.get(), "/", lapl_.get()), H5Oclose);
  if (!root.ok()) throw Error(path + ": its root group cannot be opened" + cause_suffix());
  walk.visited.insert(object_identity(root.get()));
  H5Literate(root.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, walk_link, &walk);
  if (!walk.error.empty()) throw Error(walk.error);
  return walk.arrays;
}

herr_t Reader::walk_link(hid_t group, const char* name, const H5L_info_t* link, void* data) noexcept {
  auto& walk = *static_cast<Walk*>(data);
  try {
    if (!link || link->type != H5L_TYPE_HARD) return 0;
    std::string key = walk.prefix;
    if (!key.empty()) key += "/";
    key += name;
    Handle object(H5Oopen(group, name, walk.reader->lapl_.get()), H5Oclose);
    if (!object.ok()) return 0;  // unreadable here; reading a key that needs it reports it
    const std::string id = object_identity(object.get());
    if (id.empty() || !walk.visited.insert(id).second) return 0;
    const H5I_type_t kind = H5Iget_type(object.get());
    if (kind == H5I_GROUP) {
      if (walk.depth >= kMaxGroupDepth) {
        walk.error = walk.reader->path;
        walk.error += ": ";
        walk.error += key;
        walk.error += ": nested more than ";
        walk.error += std::to_string(kMaxGroupDepth);
        walk.error += " groups deep (a corrupt or hostile file?)";
        return -1;
      }
      const std::string outer_prefix = walk.prefix;
      walk.prefix = key;
      ++walk.depth;
      H5Literate(object.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, walk_link, &walk);
      --walk.depth;
      walk.prefix = outer_prefix;
      if (!walk.error.empty()) return -1;
    } else if (kind == H5I_DATASET) {
      ArrayInfo info;
      info.key = key;
      Handle type(H5Dget_type(object.get()), H5Tclose);
      info.dtype = type.ok() ? dtype_name(type.get()) : "other";
      Handle space(H5Dget_space(object.get()), H5Sclose);
      const int rank = space.ok() ? H5Sget_simple_extent_ndims(space.get()) : 0;
      if (rank > 0 && rank <= H5S_MAX_RANK) {
        std::vector<hsize_t> dims(rank);
        H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
        info.shape.assign(dims.begin(), dims.end());
      }
      walk.arrays.push_back(std::move(info));
    }
  } catch (const std::exception& e) {
    walk.error = walk.reader->path;
    walk.error += ": ";
    walk.error += e.what();
    return -1;
  } catch (...) {
    walk.error = walk.reader->path + ": cannot list its datasets";
    return -1;
  }
  return 0;
}

hid_t Reader::open_file(const std::string& path) {
  silence_hdf5();
  namespace fs = std::filesystem;
  if (!fs::exists(path)) throw Error(path + ": no such file");
  if (fs::is_directory(path)) throw Error(path + ": is a directory, not an HDF5 file");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw Error(path + ": not an HDF5 file (or its header is corrupt)");
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw Error(path + ": cannot be opened as HDF5 (truncated or corrupt)" + cause_suffix());
  return file;
}

std::string Reader::read_failure() const {
  std::string message = "cannot be read (the file is truncated or corrupt)";
  message += cause_suffix();
  return message;
}

std::string Reader::external_target(const std::string& key, const H5L_info_t& link) const {
  const std::size_t size = link.u.val_size;
  if (size == 0 || size > 65536) return "another file";
  std::vector<char> value(size);
  if (H5Lget_val(file_.get(), key.c_str(), value.data(), size, lapl_.get()) < 0) return "another file";
  unsigned flags = 0;
  const char* file_name = nullptr;
  const char* object_path = nullptr;
  if (H5Lunpack_elink_val(value.data(), size, &flags, &file_name, &object_path) < 0 || !file_name || !object_path)
    return "another file";
  std::string target = file_name;
  target += ":";
  target += object_path;
  return target;
}

Handle Reader::open_object(const std::string& key) const {
  if (!exists(key)) fail(key, "is missing");
  Handle object(H5Oopen(file_.get(), key.c_str(), lapl_.get()), H5Oclose);
  if (!object.ok()) fail(key, "cannot be opened" + cause_suffix());
  return object;
}

std::string Reader::position(const std::vector<std::uint64_t>& dims, std::uint64_t index, std::uint64_t per_row) {
  std::string text = "row ";
  text += std::to_string(index / per_row);
  if (dims.size() >= 2 && per_row > 1) {
    text += ", column ";
    text += std::to_string(index % per_row);
  }
  return text;
}

void Reader::read_as_float32(const std::string& key, hid_t dataset, const std::vector<std::uint64_t>& dims,
                             std::uint64_t n, float* out) const {
  auto convert = [&](const double* values, std::uint64_t count, std::uint64_t first_index, std::uint64_t per_row) {
    constexpr double largest = std::numeric_limits<float>::max();
    for (std::uint64_t i = 0; i < count; ++i) {
      const double v = values[i];
      if (std::isfinite(v) && std::abs(v) > largest) {
        std::string message = position(dims, first_index + i, per_row);
        message += ": ";
        message += number_text(v);
        message += " is outside float32 range";
        fail(key, message);
      }
      out[first_index + i] = static_cast<float>(v);
    }
  };
  if (dims.empty()) {  // a scalar
    double v = 0;
    if (H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v) < 0) fail(key, read_failure());
    convert(&v, 1, 0, 1);
    return;
  }
  const std::uint64_t rows = dims[0];
  const std::uint64_t per_row = n / rows;
  std::uint64_t rows_per_block = std::max<std::uint64_t>(1, (std::uint64_t(1) << 20) / per_row);
  // Blocks of whole chunks, so that no chunk is decompressed twice.
  Handle dcpl(H5Dget_create_plist(dataset), H5Pclose);
  std::vector<hsize_t> chunk(dims.size());
  if (dcpl.ok() && H5Pget_layout(dcpl.get()) == H5D_CHUNKED &&
      H5Pget_chunk(dcpl.get(), int(chunk.size()), chunk.data()) == int(dims.size()) && chunk[0] > 0)
    rows_per_block = std::max<std::uint64_t>(1, rows_per_block / chunk[0]) * chunk[0];
  std::vector<double> block(std::min(rows, rows_per_block) * per_row);
  Handle file_space(H5Dget_space(dataset), H5Sclose);
  if (!file_space.ok()) fail(key, read_failure());
  for (std::uint64_t first = 0; first < rows; first += rows_per_block) {
    const std::uint64_t count = std::min(rows_per_block, rows - first);
    std::vector<hsize_t> start(dims.size(), 0), extent(dims.begin(), dims.end());
    start[0] = first;
    extent[0] = count;
    const hsize_t block_elements = count * per_row;
    // The block's own shape in memory: HDF5 then copies whole runs instead of element by element.
    Handle memory_space(H5Screate_simple(int(extent.size()), extent.data(), nullptr), H5Sclose);
    if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, extent.data(), nullptr) < 0 ||
        !memory_space.ok() ||
        H5Dread(dataset, H5T_NATIVE_DOUBLE, memory_space.get(), file_space.get(), H5P_DEFAULT, block.data()) < 0)
      fail(key, read_failure());
    convert(block.data(), block_elements, first * per_row, per_row);
  }
}

}  // namespace edac::data::hdf5
