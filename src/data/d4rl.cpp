#include "data/d4rl.h"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <mutex>
#include <new>

#include "core/error.h"
#include "core/temporary_files.h"
#include "data/hdf5_reader.h"

namespace edac::data {
namespace {

using hdf5::Handle;
using hdf5::Reader;
using hdf5::silence_hdf5;

// (N,) or (N, 1) → N; anything else is an error.
std::uint64_t vector_length(const Reader& r, const std::string& key, const std::vector<std::uint64_t>& dims) {
  if (dims.size() == 1) return dims[0];
  if (dims.size() == 2 && dims[1] == 1) return dims[0];
  std::string s;
  for (auto d : dims) {
    if (!s.empty()) s += ", ";
    s += std::to_string(d);
  }
  r.fail(key, "has shape (" + s + "), expected (N,) or (N, 1)");
}

int matrix_width(const Reader& r, const std::string& key, const std::vector<std::uint64_t>& dims) {
  if (dims.size() != 2) r.fail(key, "has rank " + std::to_string(dims.size()) + ", expected a 2-D (N, dim) array");
  // Widths are ints everywhere after reading.
  if (dims[1] > std::uint64_t(std::numeric_limits<int>::max()))
    r.fail(key, "has width " + std::to_string(dims[1]) + ", more than edac supports");
  return static_cast<int>(dims[1]);
}

}  // namespace

DatasetName parse_dataset_name(const std::string& path_or_id) {
  std::string base = std::filesystem::path(path_or_id).filename().string();
  const auto dot = base.rfind(".hdf5");
  if (dot != std::string::npos) base = base.substr(0, dot);
  DatasetName n;
  const std::vector<std::string> envs = {"halfcheetah", "hopper", "walker2d", "walker", "ant"};
  for (const auto& env : envs) {
    if (base.rfind(env + "_", 0) == 0 || base.rfind(env + "-", 0) == 0) {
      n.env = env == "walker" ? "walker2d" : env;
      base = base.substr(env.size() + 1);
      break;
    }
  }
  if (n.env.empty()) return n;
  const auto v = base.rfind("-v");
  if (v != std::string::npos) {
    n.version = base.substr(v + 1);
    base = base.substr(0, v);
  } else {
    n.version = "v0";
  }
  for (auto& c : base)
    if (c == '_') c = '-';
  if (base == "mixed") base = "medium-replay";  // v0's name for medium-replay
  n.kind = base;
  return n;
}

namespace {

D4rlDataset read_d4rl_file(const std::string& path) {
  Reader r(path);
  D4rlDataset ds;
  ds.path = path;
  ds.arrays = r.list_arrays();

  for (const char* key : {"observations", "actions", "rewards", "terminals"})
    if (!r.exists(key)) r.fail(key, "is missing (D4RL requires observations, actions, rewards and terminals)");

  std::vector<std::uint64_t> dims;
  ds.observations = r.floats("observations", dims);
  ds.obs_dim = matrix_width(r, "observations", dims);
  ds.rows = static_cast<std::int64_t>(dims[0]);
  auto check_rows = [&](const std::string& key, std::uint64_t n) {
    if (static_cast<std::int64_t>(n) != ds.rows)
      r.fail(key, "has " + std::to_string(n) + " rows, but observations has " + std::to_string(ds.rows));
  };
  ds.actions = r.floats("actions", dims);
  ds.act_dim = matrix_width(r, "actions", dims);
  check_rows("actions", dims[0]);
  ds.rewards = r.floats("rewards", dims);
  check_rows("rewards", vector_length(r, "rewards", dims));
  ds.terminals = r.flags("terminals", dims);
  check_rows("terminals", vector_length(r, "terminals", dims));
  if (r.exists("timeouts")) {
    ds.timeouts = r.flags("timeouts", dims);
    check_rows("timeouts", vector_length(r, "timeouts", dims));
    ds.has_timeouts = true;
  }
  if (r.exists("next_observations")) {
    ds.next_observations = r.floats("next_observations", dims);
    if (matrix_width(r, "next_observations", dims) != ds.obs_dim)
      r.fail("next_observations", "has width " + std::to_string(dims[1]) + ", but observations has " +
                                      std::to_string(ds.obs_dim));
    check_rows("next_observations", dims[0]);
    ds.has_next_observations = true;
  }
  if (r.exists("infos/qpos")) {
    ds.qpos = r.floats("infos/qpos", dims);
    ds.nq = matrix_width(r, "infos/qpos", dims);
    check_rows("infos/qpos", dims[0]);
  }
  if (r.exists("infos/qvel")) {
    ds.qvel = r.floats("infos/qvel", dims);
    ds.nv = matrix_width(r, "infos/qvel", dims);
    check_rows("infos/qvel", dims[0]);
  }
  if (r.exists("infos/action_log_probs")) {
    ds.action_log_probs = r.floats("infos/action_log_probs", dims);
    check_rows("infos/action_log_probs", vector_length(r, "infos/action_log_probs", dims));
  }
  for (const auto& a : ds.arrays) {
    if (a.key.rfind("metadata/", 0) != 0) continue;
    if (auto text = r.scalar_text(a.key)) {
      ds.metadata[a.key.substr(9)] = *text;
    } else if ((a.shape.size() == 1 || a.shape.size() == 2) &&
               (a.dtype.rfind("float", 0) == 0 || a.dtype.rfind("int", 0) == 0 || a.dtype.rfind("uint", 0) == 0) &&
               std::all_of(a.shape.begin(), a.shape.end(), [](std::uint64_t d) { return d > 0; })) {
      // Nothing of training needs these: one that cannot be read as float32 (a value past
      // float32's range, storage never written, the memory budget) is left out, not the file.
      try {
        MetadataArray m;
        const std::vector<float> values = r.floats(a.key, m.shape);
        m.values.assign(values.begin(), values.end());
        ds.metadata_arrays[a.key.substr(9)] = std::move(m);
      } catch (const Error&) {
      }
    }
  }
  const DatasetName from_name = parse_dataset_name(path);
  ds.env = ds.metadata.count("env") ? parse_dataset_name(ds.metadata["env"] + "-x").env : from_name.env;
  if (ds.env.empty()) ds.env = from_name.env;
  ds.kind = ds.metadata.count("kind") ? ds.metadata["kind"] : from_name.kind;
  ds.version = ds.metadata.count("version") ? ds.metadata["version"] : from_name.version;
  return ds;
}

}  // namespace

D4rlDataset read_d4rl(const std::string& path) {
  return hdf5::with_file_errors(path, [&] { return read_d4rl_file(path); });
}

void validate(const D4rlDataset& ds, const std::optional<ExpectedDims>& expected, double max_action) {
  const std::string& p = ds.path;
  auto fail = [&](const std::string& key, const std::string& what) { throw Error(p + ": " + key + ": " + what); };
  // The arrays must have the sizes their dimensions say (read_d4rl and read_minari make them
  // so; a dataset built in memory may not), or the checks below would index past them.
  auto check_size = [&](std::size_t size, std::int64_t width, const char* key) {
    const bool consistent = ds.rows >= 0 && width >= 1 &&
                            size == static_cast<std::uint64_t>(ds.rows) * static_cast<std::uint64_t>(width);
    if (!consistent) {
      std::string what = "holds ";
      what += std::to_string(size);
      what += " values, but rows × width is ";
      what += std::to_string(ds.rows);
      what += " × ";
      what += std::to_string(width);
      fail(key, what);
    }
  };
  check_size(ds.observations.size(), ds.obs_dim, "observations");
  check_size(ds.actions.size(), ds.act_dim, "actions");
  check_size(ds.rewards.size(), 1, "rewards");
  check_size(ds.terminals.size(), 1, "terminals");
  if (ds.has_timeouts) check_size(ds.timeouts.size(), 1, "timeouts");
  if (ds.has_next_observations) check_size(ds.next_observations.size(), ds.obs_dim, "next_observations");
  if (!ds.qpos.empty()) check_size(ds.qpos.size(), ds.nq, "infos/qpos");
  if (!ds.qvel.empty()) check_size(ds.qvel.size(), ds.nv, "infos/qvel");
  if (ds.rows < 2) fail("observations", "has " + std::to_string(ds.rows) + " rows; at least 2 are needed");
  if (expected) {
    if (expected->obs_dim && ds.obs_dim != expected->obs_dim)
      fail("observations", "has width " + std::to_string(ds.obs_dim) + ", but the environment's observation has " +
                               std::to_string(expected->obs_dim) + " dimensions (a dataset of another env?)");
    if (expected->act_dim && ds.act_dim != expected->act_dim)
      fail("actions", "has width " + std::to_string(ds.act_dim) + ", but the environment has " +
                          std::to_string(expected->act_dim) + " action dimensions (a dataset of another env?)");
    if (expected->nq && ds.nq && ds.nq != expected->nq) fail("infos/qpos", "width does not match the env's nq");
    if (expected->nv && ds.nv && ds.nv != expected->nv) fail("infos/qvel", "width does not match the env's nv");
  }
  auto finite = [&](const std::vector<float>& v, int width, const char* key) {
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        fail(key, "non-finite value " + std::to_string(v[i]) + " at row " + std::to_string(i / width) + ", column " +
                      std::to_string(i % width));
  };
  finite(ds.observations, ds.obs_dim, "observations");
  finite(ds.actions, ds.act_dim, "actions");
  finite(ds.rewards, 1, "rewards");
  if (ds.has_next_observations) finite(ds.next_observations, ds.obs_dim, "next_observations");
  if (!ds.qpos.empty()) finite(ds.qpos, ds.nq, "infos/qpos");
  if (!ds.qvel.empty()) finite(ds.qvel, ds.nv, "infos/qvel");
  // D4RL's actions lie in [−1, 1]; allow float32 rounding at the bounds.
  const float bound = static_cast<float>(max_action) * (1.0f + 1e-6f);
  for (std::size_t i = 0; i < ds.actions.size(); ++i)
    if (std::abs(ds.actions[i]) > bound)
      fail("actions", "value " + std::to_string(ds.actions[i]) + " at row " + std::to_string(i / ds.act_dim) +
                          ", column " + std::to_string(i % ds.act_dim) + " is outside [-" + std::to_string(max_action) +
                          ", " + std::to_string(max_action) + "]");
}

namespace {

struct Writer {
  hid_t file;
  const WriteOptions& options;
  std::string path;

  // Called right after the failing HDF5 call, while its error stack still says why.
  [[noreturn]] void fail(const std::string& key) const {
    std::string message = path;
    message += ": cannot write ";
    message += key;
    message += hdf5::cause_suffix();
    throw Error(message);
  }

  // No modification times in object headers, so the same data gives the same bytes.
  Handle dataset_properties() const {
    Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_obj_track_times(dcpl.get(), 0);
    return dcpl;
  }

  void group(const std::string& key) const {
    Handle gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
    H5Pset_obj_track_times(gcpl.get(), 0);
    Handle g(H5Gcreate2(file, key.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose);
    if (!g.ok() || g.close() < 0) fail(key);
  }

  Handle link_properties() const {
    Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
    H5Pset_create_intermediate_group(lcpl.get(), 1);
    return lcpl;
  }

  void array(const std::string& key, hid_t file_type, hid_t mem_type, const void* data, std::uint64_t rows,
             std::uint64_t width) const {
    const int rank = width == 0 ? 1 : 2;
    const hsize_t dims[2] = {rows, width};
    Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
    Handle dcpl = dataset_properties();
    const hsize_t chunk[2] = {std::min<hsize_t>(rows, options.chunk_rows), width == 0 ? 1 : width};
    H5Pset_chunk(dcpl.get(), rank, chunk);
    if (options.checksum) H5Pset_fletcher32(dcpl.get());
    if (options.gzip_level > 0) H5Pset_deflate(dcpl.get(), options.gzip_level);
    Handle lcpl = link_properties();
    Handle d(H5Dcreate2(file, key.c_str(), file_type, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT), H5Dclose);
    // Chunks may stay in HDF5's cache until the dataset is closed, so closing can fail too.
    if (!d.ok() || H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0 || d.close() < 0) fail(key);
  }

  void floats(const std::string& key, const std::vector<float>& v, std::uint64_t rows, int width) const {
    if (v.empty()) return;
    array(key, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, v.data(), rows, static_cast<std::uint64_t>(width));
  }

  void bools(const std::string& key, const std::vector<std::uint8_t>& v) const {
    // h5py's bool: an int8 enum {FALSE = 0, TRUE = 1}.
    Handle type(H5Tenum_create(H5T_NATIVE_INT8), H5Tclose);
    std::int8_t f = 0, t = 1;
    H5Tenum_insert(type.get(), "FALSE", &f);
    H5Tenum_insert(type.get(), "TRUE", &t);
    std::vector<std::int8_t> values(v.begin(), v.end());
    array(key, type.get(), type.get(), values.data(), v.size(), 0);
  }

  // A numeric metadata dataset, written as float32 or int32.
  void metadata_array(const std::string& key, const MetadataArray& m) const {
    const bool ints = m.type == MetadataArray::Type::int32;
    const hid_t file_type = ints ? H5T_STD_I32LE : H5T_IEEE_F32LE;
    const hid_t mem_type = ints ? H5T_NATIVE_INT32 : H5T_NATIVE_FLOAT;
    std::vector<std::int32_t> int_values;
    std::vector<float> float_values;
    const void* data = nullptr;
    if (ints) {
      for (double v : m.values) int_values.push_back(static_cast<std::int32_t>(v));
      data = int_values.data();
    } else {
      float_values.assign(m.values.begin(), m.values.end());
      data = float_values.data();
    }
    if (m.shape.empty()) {
      scalar(key, file_type, mem_type, data);
    } else {
      array(key, file_type, mem_type, data, m.shape[0], m.shape.size() == 2 ? m.shape[1] : 0);
    }
  }

  // One value, unchunked (HDF5 cannot chunk a scalar): metadata text and numbers.
  void scalar(const std::string& key, hid_t file_type, hid_t mem_type, const void* data) const {
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle lcpl = link_properties();
    Handle dcpl = dataset_properties();
    Handle d(H5Dcreate2(file, key.c_str(), file_type, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT), H5Dclose);
    if (!d.ok() || H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0 || d.close() < 0) fail(key);
  }

  void text(const std::string& key, const std::string& value) const {
    Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), std::max<std::size_t>(value.size(), 1));
    H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
    const std::string padded = value.empty() ? std::string(1, '\0') : value;
    scalar(key, type.get(), type.get(), padded.data());
  }
};

}  // namespace

namespace {

// metadata and metadata_arrays name datasets below metadata/: each name once, none inside
// another (a dataset cannot be a group), each array as many values as its shape, int32 values
// whole and in range, float32 values finite. Checked before anything is written.
void check_metadata_keys(const std::string& path, const D4rlDataset& ds) {
  std::vector<std::string> keys;
  for (const auto& entry : ds.metadata) keys.push_back(entry.first);
  for (const auto& [key, m] : ds.metadata_arrays) {
    keys.push_back(key);
    const std::string where = path + ": metadata/" + key;
    require(m.shape.size() <= 2, where + " has " + std::to_string(m.shape.size()) + " dimensions; at most 2 are written");
    std::uint64_t count = 1;
    for (std::uint64_t d : m.shape) count *= d;
    require(count > 0, where + " has an empty dimension");
    require(m.values.size() == count, where + " holds " + std::to_string(m.values.size()) + " values; its shape " +
                                          hdf5::shape_text(m.shape) + " needs " + std::to_string(count));
    for (double v : m.values) {
      const bool ok = m.type == MetadataArray::Type::int32
                          ? v == std::floor(v) && v >= INT32_MIN && v <= INT32_MAX
                          : std::isfinite(v) && std::abs(v) <= std::numeric_limits<float>::max();
      char text[32];
      std::snprintf(text, sizeof text, "%.17g", v);
      require(ok, where + " holds " + text + ", which is not a" +
                      (m.type == MetadataArray::Type::int32 ? "n int32" : " finite float32"));
    }
  }
  std::sort(keys.begin(), keys.end());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    require(!keys[i].empty(), path + ": a metadata key is empty");
    require(i == 0 || keys[i] != keys[i - 1], path + ": metadata/" + keys[i] + " is given twice");
    // Sorted, a key's sub-keys ("policy/…") follow it directly, after any "policy…" siblings.
    for (std::size_t j = i + 1; j < keys.size() && keys[j].compare(0, keys[i].size(), keys[i]) == 0; ++j)
      require(keys[j][keys[i].size()] != '/', path + ": metadata/" + keys[i] + " is a dataset, so metadata/" + keys[j] +
                                                  " cannot be written inside it");
  }
}

void write_d4rl_file(const std::string& path, const D4rlDataset& ds, const WriteOptions& options) {
  silence_hdf5();
  require(ds.rows >= 1, path + ": refusing to write an empty dataset");
  const std::size_t N = static_cast<std::size_t>(ds.rows);
  auto check = [&](std::size_t size, std::size_t expected, const char* key) {
    require(size == expected, path + ": " + key + " holds " + std::to_string(size) + " values, expected " +
                                  std::to_string(expected));
  };
  check(ds.observations.size(), N * ds.obs_dim, "observations");
  check(ds.actions.size(), N * ds.act_dim, "actions");
  check(ds.rewards.size(), N, "rewards");
  check(ds.terminals.size(), N, "terminals");
  if (ds.has_timeouts) check(ds.timeouts.size(), N, "timeouts");
  if (ds.has_next_observations) check(ds.next_observations.size(), N * ds.obs_dim, "next_observations");
  if (!ds.qpos.empty()) check(ds.qpos.size(), N * ds.nq, "infos/qpos");
  if (!ds.qvel.empty()) check(ds.qvel.size(), N * ds.nv, "infos/qvel");
  if (!ds.action_log_probs.empty()) check(ds.action_log_probs.size(), N, "infos/action_log_probs");
  check_metadata_keys(path, ds);

  const TemporaryFileName temporary(temporary_name_of(path));  // removed if a signal ends the write
  const std::string& tmp = temporary.path();
  // Every failure names what could not be written and why (the system's error text where
  // there is one), and leaves no temporary file behind.
  auto cannot_write = [&](const std::string& what, const std::string& cause) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    std::string message = path;
    message += ": cannot write ";
    message += what;
    if (!cause.empty()) {
      message += ": ";
      message += cause;
    }
    throw Error(message);
  };
  try {
    // HDF5 1.8's file format: object headers and group links carry checksums, so a damaged
    // header is reported as such instead of being decoded (HDF5 1.8 and later, h5py among
    // them, read it).
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    if (!fapl.ok() || H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18) < 0)
      cannot_write(tmp, hdf5::error_cause());
    // That format's root group header would hold creation times: none, so the same data gives
    // the same bytes.
    Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
    if (!fcpl.ok() || H5Pset_obj_track_times(fcpl.get(), 0) < 0) cannot_write(tmp, hdf5::error_cause());
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()), H5Fclose);
    if (!file.ok()) cannot_write(tmp, hdf5::error_cause());
    Writer w{file.get(), options, path};
    w.floats("observations", ds.observations, N, ds.obs_dim);
    w.floats("actions", ds.actions, N, ds.act_dim);
    if (ds.has_next_observations) w.floats("next_observations", ds.next_observations, N, ds.obs_dim);
    w.array("rewards", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, ds.rewards.data(), N, 0);
    w.bools("terminals", ds.terminals);
    if (ds.has_timeouts) w.bools("timeouts", ds.timeouts);
    if (!ds.qpos.empty() || !ds.qvel.empty() || !ds.action_log_probs.empty()) w.group("infos");
    if (!ds.metadata.empty() || !ds.metadata_arrays.empty()) w.group("metadata");
    w.floats("infos/qpos", ds.qpos, N, ds.nq);
    w.floats("infos/qvel", ds.qvel, N, ds.nv);
    if (!ds.action_log_probs.empty())
      w.array("infos/action_log_probs", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, ds.action_log_probs.data(), N, 0);
    for (const auto& [key, value] : ds.metadata) w.text("metadata/" + key, value);
    for (const auto& [key, array] : ds.metadata_arrays) w.metadata_array("metadata/" + key, array);
    if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) cannot_write(tmp, hdf5::error_cause());
    // Closing writes what is still buffered (the superblock's end of file among it).
    if (file.close() < 0) cannot_write(tmp, hdf5::error_cause());
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  // Durable before it replaces anything.
  const int fd = ::open(tmp.c_str(), O_RDONLY);
  if (fd < 0) cannot_write(tmp, std::strerror(errno));
  if (::fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    cannot_write(tmp, std::strerror(error));
  }
  ::close(fd);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw Error(path + ": cannot move the finished file into place: " + ec.message());
  }
}

}  // namespace

void write_d4rl(const std::string& path, const D4rlDataset& ds, const WriteOptions& options) {
  try {
    write_d4rl_file(path, ds, options);
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw Error(path + ": out of memory while writing it");
  } catch (const std::exception& e) {
    throw Error(path + ": " + untagged_message(e));
  }
}

const std::vector<std::string>& dataset_kinds() {
  static const std::vector<std::string> kinds = {"random",        "medium",        "expert",
                                                 "medium-expert", "medium-replay", "full-replay"};
  return kinds;
}

}  // namespace edac::data
