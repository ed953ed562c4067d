// Internal to data/: what the D4RL and Minari readers and the D4RL writer share around HDF5's
// C API: handles that close themselves, HDF5's error stack as text, the memory budget for
// reading an untrusted file, and the words edac's messages use for types, shapes and numbers.
#pragma once
#include <hdf5.h>

#include <cstdint>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "core/error.h"

namespace edac::data::hdf5 {

// HDF5 prints its own error stack by default; we report our own messages instead. Called
// before any other HDF5 call (it also keeps HDF5 from closing files again at exit).
void silence_hdf5();

// Closes an HDF5 handle when it goes out of scope (or earlier, with close(), to see whether
// closing worked: closing a file or dataset being written is where buffered data is written).
class Handle {
 public:
  Handle(hid_t id, herr_t (*closer)(hid_t)) : id_(id), close_(closer) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  Handle& operator=(Handle&&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  herr_t close() {
    const herr_t result = id_ >= 0 ? close_(id_) : 0;
    id_ = -1;
    return result;
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// The most specific message on HDF5's error stack, which describes the last failed HDF5 call:
// the system's own text where a system call failed ("No space left on device", "File too
// large"), else the innermost description. Empty when the stack is.
std::string error_cause();

// ": <cause>" for appending to a message, or "" when HDF5 gave none.
std::string cause_suffix();

// Runs `action` and turns anything but an edac::Error it throws (std::bad_alloc, a
// std::filesystem error, ...) into an edac::Error naming the file.
template <class Action>
auto with_file_errors(const std::string& path, Action&& action) -> decltype(action()) {
  try {
    return action();
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw Error(path + ": out of memory while reading it");
  } catch (const std::exception& e) {
    std::string message = path;
    message += ": ";
    message += untagged_message(e);
    throw Error(message);
  }
}

constexpr std::uint64_t kDefaultMemoryBudget = std::uint64_t(16) << 30;  // 16 GiB

// How many bytes reading one file may allocate for its arrays: EDAC_MAX_DATASET_BYTES (a
// number of bytes, optionally with a K, M, G or T suffix for powers of 1024), else 16 GiB or
// the machine's physical memory if smaller. Read on every call, so it can change between files.
std::uint64_t memory_budget(const std::string& path);

// "float32", "int64", "bool" (h5py's enum), "string", ...: a dataset's type as messages name it.
std::string dtype_name(hid_t type);

// "(100000000, 11)"
std::string shape_text(const std::vector<std::uint64_t>& dims);

// A number as short as it can be written and read back (1e+300, -3.5e+38).
std::string number_text(double value);

// Which object an open handle is (file number and address), the same for every name that
// leads to it; empty when HDF5 cannot say.
std::string object_identity(hid_t object);

}  // namespace edac::data::hdf5
