#include "data/hdf5_support.h"

#include <unistd.h>

#include <charconv>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>

namespace edac::data::hdf5 {

void silence_hdf5() {
  static std::once_flag once;
  std::call_once(once, [] {
    // A file whose close failed (a full disk, a file-size limit) stays open inside HDF5, which
    // closes it again in its exit handler and crashes there, after edac has reported the error
    // and removed the file. The handler is not needed: the process's files close with it.
    // (It must be asked for before HDF5's first call; every HDF5 path in edac starts here.)
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  });
}

std::string error_cause() {
  struct Found {
    std::string innermost, system;
  } found;
  auto visit = [](unsigned, const H5E_error2_t* entry, void* data) -> herr_t {
    auto* f = static_cast<Found*>(data);
    try {
      std::string text = entry && entry->desc ? entry->desc : "";
      if (text.empty() && entry) {
        char minor[256] = {};
        H5E_type_t type;
        if (H5Eget_msg(entry->min_num, &type, minor, sizeof(minor)) > 0) text = minor;
      }
      if (f->innermost.empty()) f->innermost = text;  // walking upward: the first is the innermost
      // HDF5's system-call errors read "..., errno = 28, error message = 'No space left on device', ...".
      const std::string marker = "error message = '";
      const auto at = text.find(marker);
      if (f->system.empty() && at != std::string::npos) {
        const auto begin = at + marker.size();
        const auto end = text.find('\'', begin);
        f->system = text.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
      }
    } catch (...) {
      return -1;
    }
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, visit, &found);
  return !found.system.empty() ? found.system : found.innermost;
}

std::string cause_suffix() {
  const std::string cause = error_cause();
  if (cause.empty()) return "";
  std::string suffix = ": ";
  suffix += cause;
  return suffix;
}

std::uint64_t memory_budget(const std::string& path) {
  const char* text = std::getenv("EDAC_MAX_DATASET_BYTES");
  if (text && *text) {
    const char* end = text + std::strlen(text);
    std::uint64_t value = 0;
    const auto [rest, error] = std::from_chars(text, end, value);
    int shift = 0;
    if (error == std::errc() && rest + 1 == end) {
      switch (*rest) {
        case 'K': case 'k': shift = 10; break;
        case 'M': case 'm': shift = 20; break;
        case 'G': case 'g': shift = 30; break;
        case 'T': case 't': shift = 40; break;
        default: shift = -1;
      }
    }
    const bool overflows = shift > 0 && value > (std::numeric_limits<std::uint64_t>::max() >> shift);
    if (error != std::errc() || value == 0 || shift < 0 || (rest != end && rest + 1 != end) || overflows) {
      std::string message = path;
      message += ": EDAC_MAX_DATASET_BYTES is '";
      message += text;
      message += "', expected a positive number of bytes (such as 8000000000 or 8G)";
      throw Error(message);
    }
    return value << shift;
  }
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page_size = ::sysconf(_SC_PAGESIZE);
  if (pages > 0 && page_size > 0 &&
      std::uint64_t(pages) < kDefaultMemoryBudget / std::uint64_t(page_size))
    return std::uint64_t(pages) * std::uint64_t(page_size);
  return kDefaultMemoryBudget;
}

std::string dtype_name(hid_t type) {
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

std::string shape_text(const std::vector<std::uint64_t>& dims) {
  std::string text = "(";
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (i > 0) text += ", ";
    text += std::to_string(dims[i]);
  }
  if (dims.size() == 1) text += ",";
  text += ")";
  return text;
}

std::string number_text(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string object_identity(hid_t object) {
  std::string id;
#if H5_VERSION_GE(1, 12, 0)
  H5O_info2_t info;
  if (H5Oget_info3(object, &info, H5O_INFO_BASIC) < 0) return id;
  id.append(reinterpret_cast<const char*>(&info.fileno), sizeof(info.fileno));
  id.append(reinterpret_cast<const char*>(&info.token), sizeof(info.token));
#else
  H5O_info_t info;
  if (H5Oget_info2(object, &info, H5O_INFO_BASIC) < 0) return id;
  id.append(reinterpret_cast<const char*>(&info.fileno), sizeof(info.fileno));
  id.append(reinterpret_cast<const char*>(&info.addr), sizeof(info.addr));
#endif
  return id;
}

}  // namespace edac::data::hdf5
