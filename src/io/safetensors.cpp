#include "io/safetensors.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "core/error.h"
#include "core/temporary_files.h"
#include "core/text.h"

namespace edac::io {

namespace {

std::string hex_byte(unsigned char b) {
  const char* digits = "0123456789abcdef";
  std::string s;
  s += digits[b >> 4];
  s += digits[b & 0xf];
  return s;
}

// Throws unless `text` (a metadata key or value, or a tensor name) can go into the JSON header.
void require_utf8(const std::string& text, const std::string& path, const std::string& what) {
  const std::size_t bad = first_invalid_utf8(text);
  if (bad == std::string::npos) return;
  std::string message = path;
  message += ": ";
  message += what;
  message += " is not valid UTF-8 (byte 0x";
  message += hex_byte(static_cast<unsigned char>(text[bad]));
  message += " at offset ";
  message += std::to_string(bad);
  message += "); a safetensors header is JSON text and holds UTF-8 only";
  throw Error(message);
}


// Header JSON nested deeper than this is no safetensors header (it needs 3 levels); the limit
// keeps a hostile file from exhausting memory or the stack.
constexpr int kMaxHeaderDepth = 16;

// nlohmann keeps the last of duplicate keys; the header must have none, since a reader that
// keeps the first would see another tensor or another metadata value. This callback records
// the keys of each open object and throws on a repeat.
class DuplicateKeyCheck {
 public:
  explicit DuplicateKeyCheck(const std::string& path) : path_(path) {}
  bool operator()(int depth, nlohmann::json::parse_event_t event, const nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    if ((event == Event::object_start || event == Event::array_start) && depth >= kMaxHeaderDepth)
      throw Error(path_ + ": malformed safetensors header (nested deeper than " + std::to_string(kMaxHeaderDepth) +
                  " levels)");
    if (event == Event::object_start) open_objects_.emplace_back();
    if (event == Event::object_end && !open_objects_.empty()) open_objects_.pop_back();
    if (event == Event::key && !open_objects_.empty()) {
      const std::string& key = parsed.get_ref<const std::string&>();
      if (!open_objects_.back().insert(key).second)
        throw Error(path_ + ": duplicate key '" + key + "' in the safetensors header");
    }
    return true;
  }

 private:
  std::string path_;
  std::vector<std::set<std::string>> open_objects_;
};

// A JSON value that is a non-negative integer (nlohmann stores those as number_unsigned).
bool is_count(const nlohmann::json& v) { return v.is_number_unsigned(); }

}  // namespace


const Tensor& TensorFile::at(const std::string& name, const std::string& path) const {
  auto it = tensors.find(name);
  if (it == tensors.end()) throw Error(path + ": tensor '" + name + "' is missing");
  return it->second;
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
  const TemporaryFileName temporary(temporary_name_of(path));  // removed if a signal ends the write
  const std::string& tmp = temporary.path();
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw Error(path + ": cannot create " + tmp + ": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n <= 0) {
      ::close(fd);
      std::filesystem::remove(tmp);
      throw Error(path + ": write failed: " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const bool closed = ::close(fd) == 0;  // closed whatever fsync said: a long process must not leak it
  if (!synced || !closed) {
    std::filesystem::remove(tmp);
    throw Error(path + ": cannot flush to disk: " + std::strerror(errno));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw Error(path + ": cannot move the finished file into place: " + ec.message());
  }
  // The rename itself durable too: after a host crash the folder holds the new file, not a
  // checkpoint pruned on the strength of one that never reached the disk.
  const std::string folder = std::filesystem::path(path).parent_path().empty()
                                 ? std::string(".")
                                 : std::filesystem::path(path).parent_path().string();
  const int dir_fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

void remove_temporary_files(const std::string& folder) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec))
    if (entry.path().filename().string().find(".tmp-") != std::string::npos) std::filesystem::remove(entry.path(), ec);
}

void write_safetensors(const std::string& path, const TensorFile& file) {
  nlohmann::json header = nlohmann::json::object();
  for (const auto& [key, value] : file.metadata) {
    std::string what = "metadata key '";
    what += escape_invalid_utf8(key);
    what += "'";
    require_utf8(key, path, what);
    what = "metadata '";
    what += key;
    what += "' value";
    require_utf8(value, path, what);
  }
  if (!file.metadata.empty()) header["__metadata__"] = file.metadata;
  std::size_t offset = 0;
  for (const auto& [name, t] : file.tensors) {
    std::string what = "tensor name '";
    what += escape_invalid_utf8(name);
    what += "'";
    require_utf8(name, path, what);
    require(name != "__metadata__", path + ": a tensor cannot be named __metadata__ (the header's metadata key)");
    std::int64_t n = 1;
    for (auto d : t.shape) {
      require(d >= 0, path + ": tensor '" + name + "' has a negative dimension");
      n *= d;
    }
    require(n == static_cast<std::int64_t>(t.values.size()), path + ": tensor '" + name + "' shape does not match its data");
    const std::size_t bytes = t.values.size() * sizeof(float);
    header[name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text;
  try {
    text = header.dump();
  } catch (const nlohmann::json::exception& e) {  // not expected after the checks above
    throw Error(path + ": cannot write the safetensors header: " + untagged_message(e));
  }
  while ((text.size() + 8) % 8 != 0) text.push_back(' ');  // data 8-byte aligned, as the reference writer pads
  std::string out(8, '\0');
  const std::uint64_t length = text.size();
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((length >> (8 * i)) & 0xff);
  out += text;
  for (const auto& [name, t] : file.tensors)
    out.append(reinterpret_cast<const char*>(t.values.data()), t.values.size() * sizeof(float));
  write_file_atomically(path, out);
}

namespace {

// Where one tensor's bytes lie in the data section, for the coverage check.
struct DataRange {
  std::uint64_t begin = 0, end = 0;
  std::string name;
};

// Parses one tensor entry of the header, checking it against the data section's size before
// anything is allocated.
Tensor read_tensor_entry(const std::string& path, const std::string& name, const nlohmann::json& entry,
                         std::string_view data, DataRange& range) {
  const std::string where = path + ": tensor '" + name + "'";
  if (!entry.is_object()) throw Error(where + ": its header entry is a JSON " + entry.type_name() + ", not an object");
  for (const char* key : {"dtype", "shape", "data_offsets"})
    if (!entry.contains(key)) throw Error(where + ": its header entry has no \"" + key + "\"");
  const nlohmann::json& dtype = entry["dtype"];
  if (!dtype.is_string()) throw Error(where + ": dtype is a JSON " + dtype.type_name() + ", not a string");
  if (dtype.get_ref<const std::string&>() != "F32")
    throw Error(where + " has dtype " + dtype.get<std::string>() + ", expected F32");

  const nlohmann::json& shape = entry["shape"];
  if (!shape.is_array()) throw Error(where + ": shape is a JSON " + shape.type_name() + ", not a list");
  const std::uint64_t data_floats = data.size() / sizeof(float);
  Tensor t;
  for (const auto& d : shape) {
    if (!is_count(d)) throw Error(where + ": shape holds " + d.dump() + ", not a non-negative integer");
    const std::uint64_t dim = d.get<std::uint64_t>();
    if (dim > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      throw Error(where + ": shape dimension " + std::to_string(dim) + " is too large");
    t.shape.push_back(static_cast<std::int64_t>(dim));
  }
  // The number of values, compared with what the data section can hold as it is multiplied
  // up, so that no product overflows (a shape with a 0 holds no values, whatever the others).
  std::uint64_t count = 0;
  if (std::find(t.shape.begin(), t.shape.end(), 0) == t.shape.end()) {
    count = 1;
    for (const std::int64_t dim : t.shape) {
      if (count > data_floats / static_cast<std::uint64_t>(dim))  // count · dim > data_floats
        throw Error(where + " has shape " + shape.dump() + ": more values than the file's data section (" +
                    std::to_string(data.size()) + " bytes) holds");
      count *= static_cast<std::uint64_t>(dim);
    }
  }

  const nlohmann::json& offsets = entry["data_offsets"];
  if (!offsets.is_array() || offsets.size() != 2 || !is_count(offsets[0]) || !is_count(offsets[1]))
    throw Error(where + ": data_offsets is " + offsets.dump() + ", not [begin, end]");
  range.begin = offsets[0].get<std::uint64_t>();
  range.end = offsets[1].get<std::uint64_t>();
  range.name = name;
  if (range.end < range.begin || range.end > data.size())
    throw Error(where + ": data_offsets [" + std::to_string(range.begin) + ", " + std::to_string(range.end) +
                "] lie outside the data section of " + std::to_string(data.size()) + " bytes (truncated?)");
  if (range.end - range.begin != count * sizeof(float))
    throw Error(where + ": data_offsets [" + std::to_string(range.begin) + ", " + std::to_string(range.end) +
                "] hold " + std::to_string(range.end - range.begin) + " bytes, its shape " + shape_text(t.shape) +
                " needs " + std::to_string(count * sizeof(float)));
  t.values.resize(count);
  if (count > 0) std::memcpy(t.values.data(), data.data() + range.begin, count * sizeof(float));
  return t;
}

// The format requires the tensors to tile the data section: in offset order, each begins
// where the one before ends, the first at 0 and the last at the end.
void check_data_coverage(const std::string& path, std::vector<DataRange> ranges, std::uint64_t data_size) {
  std::sort(ranges.begin(), ranges.end(),
            [](const DataRange& a, const DataRange& b) { return std::tie(a.begin, a.end) < std::tie(b.begin, b.end); });
  std::uint64_t covered = 0;
  const DataRange* previous = nullptr;
  for (const DataRange& r : ranges) {
    if (r.begin < covered)
      throw Error(path + ": tensors '" + previous->name + "' and '" + r.name + "' overlap in the data section");
    if (r.begin > covered)
      throw Error(path + ": bytes [" + std::to_string(covered) + ", " + std::to_string(r.begin) +
                  ") of the data section belong to no tensor");
    covered = r.end;
    previous = &r;
  }
  if (covered != data_size)
    throw Error(path + ": the data section has " + std::to_string(data_size - covered) +
                " bytes after the last tensor's data");
}

}  // namespace

TensorFile read_safetensors(const std::string& path) {
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(path + ": cannot open: " + ec.message());
  std::string bytes(file_size, '\0');
  std::ifstream in(path, std::ios::binary);
  if (!in || !in.read(bytes.data(), static_cast<std::streamsize>(file_size))) throw Error(path + ": cannot read");
  if (bytes.size() < 8) throw Error(path + ": not a safetensors file (shorter than its 8-byte header length)");
  std::uint64_t length = 0;
  for (int i = 0; i < 8; ++i) length |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[i])) << (8 * i);
  if (length > bytes.size() - 8)
    throw Error(path + ": not a safetensors file (its first 8 bytes give a header length of " + std::to_string(length) +
                " bytes, more than the " + std::to_string(bytes.size() - 8) + " bytes that follow them)");
  if (length == 0 || bytes[8] != '{')
    throw Error(path + ": not a safetensors file (the header after the 8-byte length does not start with '{')");
  const std::string_view header_text(bytes.data() + 8, length);
  // nlohmann's lexer takes a NUL byte for the end of its input and would ignore what follows.
  if (const auto nul = header_text.find('\0'); nul != std::string_view::npos)
    throw Error(path + ": malformed safetensors header: a NUL byte at offset " + std::to_string(nul));
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(header_text, DuplicateKeyCheck(path));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path + ": malformed safetensors header: " + escape_invalid_utf8(untagged_message(e)));
  }
  if (!header.is_object()) throw Error(path + ": malformed safetensors header (not an object)");
  const std::string_view data = std::string_view(bytes).substr(8 + length);
  TensorFile file;
  std::vector<DataRange> ranges;
  for (const auto& [name, entry] : header.items()) {
    if (name == "__metadata__") {
      if (!entry.is_object())
        throw Error(path + ": __metadata__ in the safetensors header is a JSON " + std::string(entry.type_name()) +
                    ", not an object of strings");
      for (const auto& [key, value] : entry.items()) {
        if (!value.is_string())
          throw Error(path + ": metadata '" + key + "' is a JSON " + std::string(value.type_name()) +
                      ", not a string (safetensors metadata maps strings to strings)");
        file.metadata[key] = value.get<std::string>();
      }
      continue;
    }
    DataRange range;
    file.tensors[name] = read_tensor_entry(path, name, entry, data, range);
    ranges.push_back(std::move(range));
  }
  check_data_coverage(path, std::move(ranges), data.size());
  return file;
}

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  s += ")";
  return s;
}

}  // namespace edac::io
